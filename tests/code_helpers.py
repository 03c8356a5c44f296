"""Helpers of the code-driver tests: fake code executables and small lattice ICs (no glass to relax)."""
from __future__ import annotations

import os
import stat
import sys
from pathlib import Path

from sphtest.problems import common
from sphtest.problems.sod import ic as sod_ic

FAKES = Path(__file__).resolve().parent / "fake_codes"
SPHTEST_ROOT = Path(__import__("sphtest").__file__).resolve().parents[1]
SWIFT_1D = "--with-hydro-dimension=1 --with-adiabatic-index=7/5 --with-hydro=sphenix --with-kernel=cubic-spline"
SWIFT_3D_53 = "--with-hydro-dimension=3 --with-adiabatic-index=5/3 --with-hydro=minimal"


def fake_code(folder: Path, kind: str, name: str | None = None, config: str | None = None) -> Path:
    """An executable ``folder/name`` running ``fake_codes/fake_<kind>.py`` with this Python.

    The script carries what a driver reads from a real binary: SWIFT's configure options
    (passed as --config), pkdgrav3's version string and dialect name (in a comment).
    """
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / (name or kind)
    extra = f" --config '{config}'" if config else ""
    path.write_text("#!/bin/sh\n"
                    "# pkdgrav3.1.2 Joachim Stadel & Doug Potter (fake; reads bNewSPH files)\n"
                    f'PYTHONPATH="{SPHTEST_ROOT}{os.pathsep}{FAKES}${{PYTHONPATH:+{os.pathsep}$PYTHONPATH}}" '
                    f'exec "{sys.executable}" "{FAKES / f"fake_{kind}.py"}"{extra} "$@"\n')
    path.chmod(path.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    return path


def lattice_sod(prefix: Path, dim: int, resolution: int, n_steps: int, out_interval: int, **kwargs):
    """A Sod IC from lattices (``sphtest ic``'s tube layout, no relaxed glass): PREFIX.tipsy/.par/.json."""
    layout = sod_ic.sod_layout(dim, resolution, cross=kwargs.pop("cross", None))
    left = common.lattice_block(layout.left.shape, layout.left.box)
    right = common.lattice_block(layout.right.shape, layout.right.box)
    ic = sod_ic.sod_from_blocks(layout, left, right, n_steps=n_steps, dDelta=0.01, out_interval=out_interval,
                                **kwargs)
    return common.write_ic(prefix, ic)
