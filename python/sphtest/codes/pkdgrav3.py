"""pkdgrav3: its native parameter file and Tipsy, its threads (``-sz``), its .log for cost.

sphtest's .par files are pkdgrav3's 2023 dialect plus sphtest's own names
(``iSphDimension``, ``bSphRungLimiter``...). The driver writes the file pkdgrav3
reads without them: a sphtest-only name set to what pkdgrav3 does anyway is dropped
(noted in the record); one asking for something pkdgrav3 cannot do makes the run
not applicable, with the reason. See docs/codes/pkdgrav3.md.
"""
from __future__ import annotations

import os
import re
from pathlib import Path

from . import base
from ..errors import UserError
from ..io import params as params_mod, tipsy

# sphtest-only names: (what pkdgrav3 does, why), by name. A file value equal to it is dropped.
NATIVE = {
    "iSphDimension": (3, "pkdgrav3 is 3D only"),
    "bSphCourantStep": (True, "pkdgrav3 always applies its Courant criterion"),
    "bSphAccelStep": (True, "pkdgrav3 (thesis commit, after its 2023-05-24 fix) always applies the "
                            "acceleration criterion dEta"),
    "bSphRungLimiter": (False, "pkdgrav3 has no neighbour rung limiter that wakes inactive particles"),
    "bSphPkdgravSteps": (True, "pkdgrav3's own time steps"),
    "bSphBalsara": (False, "pkdgrav3's NewSPH has no Balsara switch"),
    "dSphConductivity": (0.0, "pkdgrav3's NewSPH has no artificial conductivity"),
    "dSphDensityTol": (None, "pkdgrav3's fBall iteration has a built-in tolerance"),
}
_VERSION = re.compile(rb"pkdgrav(\d+\.\d+(?:\.\d+)?) Joachim Stadel")


SOFTENING_NOTE = ("pkdgrav3 takes a gas particle's Tipsy hsmooth as its softening when dSoft is unset, and "
                  "its SPH tree walks open cells by it (on the 3D tube every particle then meets all 27 N "
                  "periodic images, ~250x the cost); with gravity off the softening has no other effect, so "
                  "the driver sets dSoft to a hundredth of the smallest hsmooth")


def softening(ic_path: Path) -> float:
    """dSoft the driver sets when the file does not: a hundredth of the IC's smallest hsmooth."""
    hsmooth = tipsy.read(ic_path).gas["hsmooth"].astype(float)
    positive = hsmooth[hsmooth > 0]
    return float(positive.min() / 100.0) if positive.size else 1e-6


def _same(a, b) -> bool:
    if isinstance(b, bool) or isinstance(a, bool):
        return bool(a) == bool(b)
    try:
        return float(a) == float(b)
    except (TypeError, ValueError):
        return a == b


class Pkdgrav3(base.Driver):
    name = "pkdgrav3"
    title = "pkdgrav3"
    needs = "a pkdgrav3 binary (the thesis commit c38a5b12 reads sphtest's 2023 dialect; docs/codes/pkdgrav3.md)"
    executables = ("pkdgrav3",)
    slowdown = 5.0
    options = {"softening": ("auto", "auto: set dSoft when the file does not; file: leave it unset, so pkdgrav3 "
                                     "softens each gas particle by its Tipsy hsmooth")}

    def describe(self, path: str, source: str) -> base.Binary:
        try:
            data = Path(path).read_bytes()
        except OSError as err:
            return base.Binary(self.name, path, source, problem=f"unreadable: {err.strerror}")
        match = _VERSION.search(data)
        if match is None:
            return base.Binary(self.name, path, source, problem="no pkdgrav version string in the binary")
        build = {"dimension": 3, "dialect": "2023" if b"bNewSPH" in data else "3.3",
                 "hdf5": b"H5Fopen" in data, "cuda": b"cudaMalloc" in data}
        return base.Binary(self.name, path, source, version=match.group(1).decode(), build=build)

    def refused(self, run: base.RunInput) -> str | None:
        """Why pkdgrav3 cannot run the file's sphtest-only settings (None: it can)."""
        if run.dim != 3:
            return f"pkdgrav3 is 3D only; the scene is {run.dim}D"
        for name, value in run.explicit.items():
            if name in NATIVE:
                native, why = NATIVE[name]
                if native is None or not _same(value, native):
                    return f"{name} = {value!r} is sphtest-only and {why}"
        return None

    def cannot_run(self, run: base.RunInput, binary: base.Binary) -> str | None:
        if binary.build.get("dialect") != run.par.dialect:
            return f"{Path(binary.path).name} reads the {binary.build.get('dialect')} dialect; the file is {run.par.dialect}"
        return self.refused(run)

    def settings(self, run: base.RunInput) -> list:
        """The mapping rows: every parameter passes as it is, sphtest's own are dropped or have no equivalent."""
        rows = [base.Setting("(pkdgrav3 parameters)", "as in the file", "the same names", None,
                             "pkdgrav3 reads its own dialect")]
        explicit = run.explicit
        for name, (native, why) in NATIVE.items():
            value = run.values.get(name)
            if name in explicit:
                rows.append(base.Setting(name, value, "(dropped)", native, why))
            elif native is None or not _same(value, native):
                rows.append(base.Setting(name, value, None, native, why))
        return rows

    def prepare(self, run: base.RunInput, binary: base.Binary, folder: Path) -> base.Plan:
        values = {k: v for k, v in run.explicit.items() if k not in params_mod.SPHTEST_PARAMETERS}
        values["achInFile"] = os.path.relpath(run.ic_path, folder)
        values["achOutName"] = run.outname
        soft = None
        choice = self.option(run, "softening")
        if choice not in ("auto", "file"):
            raise UserError(f"--code-option softening={choice}: expected auto or file")
        if "dSoft" not in values and choice == "auto":
            soft = softening(run.ic_path)
            values["dSoft"] = soft
        par = folder / f"{run.outname}.pkdgrav3.par"
        params_mod.write(par, values, dialect=run.par.dialect,
                         comment=f"pkdgrav3's file, written by sphtest from {run.parfile.name}")
        env = {}
        if hasattr(os, "geteuid") and os.geteuid() == 0:  # OpenMPI refuses root without these
            env = {"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}
        argv = [binary.path, "-sz", str(max(1, run.threads)), par.name]
        rows = self.settings(run)
        if soft is not None:
            rows.append(base.Setting("(no dSoft)", None, "dSoft", soft, SOFTENING_NOTE))
        # its stdout says where it is (which walk, which step); its .log holds only energy rows
        return base.Plan(argv=argv, env=env, files=[par], settings=rows,
                         logs=[folder / f"{run.outname}.{self.name}.out", folder / f"{run.outname}.log"])

    def snapshots(self, run: base.RunInput, folder: Path) -> list[base.SnapshotRef]:
        wanted = set(run.output_steps())
        return [base.SnapshotRef(step, base.read_tipsy_time(path), path)
                for step, path in base.tipsy_steps(folder, run.outname).items() if step in wanted]

    def cost(self, run: base.RunInput, folder: Path) -> base.Cost:
        return log_cost(folder / f"{run.outname}.timing", folder / f"{run.outname}.{self.name}.out")


_ACTIVE = re.compile(r"nActive = (\d+)/(\d+)")
_FORCES = "Calculating SPH forces"


def log_cost(timing: Path, stdout: Path) -> base.Cost:
    """Steps and seconds from the .timing file (one row of timers per step), particle updates from stdout.

    A force pass's active count is that of the domain decomposition before it
    ("nActive = A/N"); the start-up pass at step 0 is counted, as SWIFT's step 0 is.
    """
    steps, seconds = 0, 0.0
    if timing.is_file():
        for line in timing.read_text(errors="replace").splitlines():
            cols = line.split()
            if not cols or line.lstrip().startswith("#"):
                continue
            try:
                seconds += sum(float(c) for c in cols[1:])
            except ValueError:
                continue
            steps += 1
    updates = None
    if stdout.is_file():
        active, total = None, 0
        for line in stdout.read_text(errors="replace").splitlines():
            match = _ACTIVE.search(line)
            if match:
                active = int(match.group(1))
            elif line.startswith(_FORCES) and active is not None:
                total += active
        updates = total or None
    if not steps:
        return base.Cost(particle_updates=updates)
    return base.Cost(steps=steps, particle_updates=updates, seconds=seconds)


DRIVER = Pkdgrav3()
NAME = DRIVER.name
# The module interface every driver has (sphtest.codes).
describe, prepare, command, snapshots, read_snapshot, cost = DRIVER.interface()
