"""The stability suite on another code (`sphtest suite stability --code NAME`).

Which variants the code can express, and each variant's run through
``sphtest run PAR --code NAME``, read back as the run the case's detector reads.
A variant is ``not applicable`` (with the reason) when the code's driver has no
equivalent for a setting that tells it from the case's other variants (a "no
equivalent" row of the driver's plan that is not every variant's), when the binary
cannot run the scene (dimension, adiabatic index, kernel), or when the case is not
a run of a code at all. A run stopped by its budget or the no-progress watch is a
``hang``, one that exits non-zero a ``crash``, as in ``suite smoke --code``.
"""
from __future__ import annotations

import contextlib
import os
from pathlib import Path

from . import suite_codes

# Cases whose detector judges sphtest itself rather than a run.
NOT_RUNS = {
    "contradiction": "a check of sphtest's own parameter-file reader, not a run of the code",
    "pairing": "relaxes a glass with sphtest's own engine at each kernel, not a run of the code",
    "random-ic": "judged on the IC's density noise (sphtest's random positions against its glass), not on a run",
}


class RunStopped(Exception):
    """The code's run did not end well (hang, crash): the variant's record says how."""

    def __init__(self, status: str, reason: str, last_lines: list):
        super().__init__(reason)
        self.status, self.reason, self.last_lines = status, reason, last_lines


def code_options(options):
    """The suite's options with the binaries' paths absolute (each variant runs in its own folder);
    a one-line error now when no usable binary is found, rather than one per variant."""
    from dataclasses import replace

    from .. import codes
    from ..errors import UserError

    # abspath, not resolve: a venv's bin/python is a symlink that must stay the venv's
    options = replace(options, code_paths=tuple(os.path.abspath(Path(p).expanduser()) for p in options.code_paths))
    driver = codes.get(options.code).DRIVER
    found = driver.find(options.code_paths)
    if not any(b.problem is None for b in found):
        where = f"{found[0].path}: {found[0].problem}" if found else "no binary found (--code-path, " \
                f"{driver.env_var}, config or PATH)"
        raise UserError(f"--code {driver.name}: {where}; expected {driver.needs}")
    return options


def distinguishing_keys(case) -> set:
    """The settings whose value is not the same in every variant of ``case``."""
    keys = {k for v in case.variants for k in v.changes}
    return {k for k in keys if len({repr(v.changes.get(k)) for v in case.variants}) > 1}


def _plan(driver, par: Path, options) -> list:
    """The driver's "no equivalent" rows for ``par`` ([(setting name, line)]); NotApplicable for the scene."""
    from ..codes import external

    par = par.resolve()
    with contextlib.chdir(par.parent):
        run = external.load_run(Path(par.name), [], 1, options=external.parse_options(options.code_options))
        binary = driver.choose(driver.find(options.code_paths), run)
        plan = driver.prepare(run, binary, par.parent)
    return [(s.sphtest, line) for s, line in zip([s for s in plan.settings if s.unmapped], plan.warnings())]


class VariantNotApplicable(Exception):
    """The code cannot express this variant (or run its scene); the message names the setting."""


def applicability(case, scene_variants: dict, options) -> dict:
    """``{variant: reason it is not applicable, or None}`` from the driver's plan of each variant's .par
    (``scene_variants``: {variant name: .par} of the variants on one scene)."""
    from .. import codes
    from ..codes import base

    driver = codes.get(options.code).DRIVER
    keys = distinguishing_keys(case)
    plans, out = {}, {}
    for name, par in scene_variants.items():
        try:
            plans[name] = _plan(driver, par, options)
        except base.NotApplicable as why:
            out[name] = str(why)
    for name, rows in plans.items():
        others = [{line for _, line in plans[o]} for o in plans if o != name]
        own = [line for setting, line in rows if setting in keys or not all(line in lines for lines in others)]
        out[name] = own[0] if own else None
    return out


def run_on_code(par: Path, scene: dict, ctx, case_name: str):
    """Run ``par`` on ``ctx.code``; (its run record, [(step, snapshot)]) in step order; RunStopped otherwise."""
    from .. import codes
    from ..codes import external
    from .suite_stages import run_stage, sphtest_argv

    options = ctx.code
    args = ["run", par.name, *suite_codes.run_arguments(options, case_name, str(ctx.threads or 1)), "--quiet"]
    stage = run_stage("run", sphtest_argv(*args), par.parent, par.parent, threads=ctx.threads)
    record = ctx.code_record = external.read_record(par.parent, par.stem)
    if record is None:
        raise RunStopped("crash", stage.error or "no run record written", [])
    if record.get("status") != "ok":
        status = record.get("status")
        raise RunStopped(suite_codes.VERDICTS.get(status, "error"), record.get("reason", ""),
                         record.get("last_lines", []))
    driver = codes.get(options.code).DRIVER
    snaps = [(int(s["step"]), driver.read_snapshot(par.parent / s["file"], scene)) for s in record["snapshots"]]
    return record, sorted(snaps, key=lambda item: item[0])
