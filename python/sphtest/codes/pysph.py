"""PySPH: GasDScheme (Price's grad-h SPH, ``adaptive_h_scheme='mpm'``) on the same particles.

PySPH runs in its own Python (a venv with ``pip install pysph``): the "binary" is that
interpreter (``--code-path PYTHON`` or a venv folder, ``SPHTEST_PYSPH``, the config
file, or the interpreter of a ``pysph`` command on PATH). sphtest hands it the IC as
.npz, runs :mod:`sphtest.codes.pysph_worker` there, and turns its outputs into
Tipsy snapshots ``<achOutName>.<step>`` so every verb reads them. See docs/codes/pysph.md.
"""
from __future__ import annotations

import json
import math
import os
import shutil
from pathlib import Path

import numpy as np

from . import base
from ..io import tipsy
from ..io.units import Units

# sphtest's iKernelType -> PySPH's kernel class (support 2h in each).
KERNELS = {0: "CubicSpline", 1: "WendlandQuintic", 2: "WendlandQuinticC4", 3: "WendlandQuinticC6"}
WORKER = Path(__file__).with_name("pysph_worker.py")
_PROBE = ("import sys, pysph, pysph.sph.scheme, numpy, cython; "
          "print(pysph.__version__); print(cython.__version__); print(numpy.__version__); "
          "print(sys.version.split()[0])")


def kernel_factor(n_smooth: float, dim: int) -> float:
    """PySPH's h / (m/rho)^(1/dim) for sphtest's nSmooth (V_d fBall^d n = nSmooth, fBall = 2h)."""
    unit_volume = {1: 2.0, 2: math.pi, 3: 4.0 * math.pi / 3.0}[dim]
    return 0.5 * (n_smooth / unit_volume) ** (1.0 / dim)


def _interpreter_of(script: str) -> str | None:
    """The Python in a console script's ``#!`` line (a ``pysph`` command on PATH)."""
    try:
        with open(script, "rb") as fh:
            first = fh.readline().decode(errors="replace").strip()
    except OSError:
        return None
    if first.startswith("#!") and "python" in first:
        return first[2:].split()[0]
    return None


class PySPH(base.Driver):
    name = "pysph"
    title = "PySPH"
    needs = "a Python with PySPH (python -m venv VENV && VENV/bin/pip install pysph; docs/codes/pysph.md)"
    executables = ("pysph",)
    slowdown = 100.0  # 84x sphtest's time to the 3D tube's solution (benchmarks/results/code_peers.md)

    def expand(self, entry: str) -> list[str]:
        """A venv folder stands for its Python; a ``pysph`` console script (alone or in a folder) for its interpreter."""
        path = Path(entry).expanduser()
        if path.is_dir() and (path / "bin" / "python").exists():
            return [str(path / "bin" / "python")]
        if path.is_dir():  # not a venv: a folder of binaries, as for the other codes
            return [_interpreter_of(p) or p for p in super().expand(entry)]
        if path.name == "pysph":
            return [_interpreter_of(str(path)) or str(path)]
        return [str(path)]

    def locations(self, explicit=()) -> list[tuple[str, str]]:
        return [(p if Path(p).name != "pysph" else (_interpreter_of(p) or p), source)
                for p, source in super().locations(explicit)]

    def describe(self, path: str, source: str) -> base.Binary:
        code, text = base.run_help([path, "-c", _PROBE])
        lines = text.strip().splitlines()
        if code != 0 or len(lines) < 4:
            last = lines[-1] if lines else f"exit code {code}"
            return base.Binary(self.name, path, source, problem=f"cannot import pysph: {last[:160]}")
        version, cython, numpy_version, python = lines[-4:]
        return base.Binary(self.name, path, source, version=version,
                           build={"cython": cython, "numpy": numpy_version, "python": python,
                                  "scheme": "GasDScheme mpm", "integrator": "PEC, global adaptive dt"})

    def cannot_run(self, run: base.RunInput, binary: base.Binary) -> str | None:
        kernel = int(run.values.get("iKernelType", 0))
        if kernel not in KERNELS:
            return f"iKernelType = {kernel} has no PySPH kernel here; expected one of {sorted(KERNELS)}"
        if run.values.get("bDoGravity"):
            return "bDoGravity = 1: the driver runs PySPH's gas dynamics only"
        return None

    def settings(self, run: base.RunInput) -> list:
        v, dim = run.values, run.dim
        rows = [base.Setting("iKernelType", v.get("iKernelType"), "kernel", KERNELS[int(v.get("iKernelType", 0))]),
                base.Setting("nSmooth", v.get("nSmooth"), "GasDScheme(kernel_factor)",
                             round(kernel_factor(float(v["nSmooth"]), dim), 6), "h = kernel_factor (m/rho)^(1/d)"),
                base.Setting("dConstAlpha", v.get("dConstAlpha"), "GasDScheme(alpha1)", v.get("dConstAlpha"),
                             "update_alpha1 off: constant"),
                base.Setting("dConstBeta", v.get("dConstBeta"), "GasDScheme(beta)", v.get("dConstBeta")),
                base.Setting("dConstGamma", v.get("dConstGamma"), "GasDScheme(gamma)", v.get("dConstGamma")),
                base.Setting("iSphDimension", v.get("iSphDimension"), "GasDScheme(dim)", dim),
                base.Setting("dEtaCourant", v.get("dEtaCourant"), "cfl", v.get("dEtaCourant"),
                             "one global step: cfl h / max signal speed"),
                base.Setting("nSteps", v.get("nSteps"), "tf", run.t_end),
                base.Setting("iOutInterval", v.get("iOutInterval"), "output_at_times",
                             [run.time_of(s) for s in run.output_steps()])]
        for name, note in (("dEta", "no acceleration criterion; one global time step"),
                           ("bSphRungLimiter", "one global time step: no rungs"),
                           ("iMaxRung", "one global time step: no rungs to cap"),
                           ("bGasIsentropic", "GasDScheme evolves the internal energy e"),
                           ("dSphDensityTol", "the mpm iteration's own tolerance (1e-3 on h)")):
            rows.append(base.Setting(name, v.get(name), None, note=note))
        if v.get("bSphBalsara"):
            rows.append(base.Setting("bSphBalsara", True, None, note="alpha2 and the switches are off"))
        if float(v.get("dSphConductivity", 0.0)) > 0:
            rows.append(base.Setting("dSphConductivity", v.get("dSphConductivity"), None,
                                     note="GasDScheme's conductivity (alpha2) is off"))
        if float(v.get("dVelocityDamper", 0.0)) > 0:
            rows.append(base.Setting("dVelocityDamper", v.get("dVelocityDamper"), None, note="no velocity damping"))
        return rows

    def prepare(self, run: base.RunInput, binary: base.Binary, folder: Path) -> base.Plan:
        snap = tipsy.read(run.ic_path)
        units = Units.from_dict(run.scene["units"])
        v, dim = run.values, run.dim
        h = snap.gas["hsmooth"].astype(np.float64)   # PySPH's h is fBall/2, as Tipsy's hsmooth
        u = units.u_from_T(snap.gas["temp"].astype(np.float64), run.gamma, float(v.get("dMeanMolWeight", 1.0)))
        c = np.sqrt(run.gamma * (run.gamma - 1.0) * u)
        cfl = float(v["dEtaCourant"])
        inp = folder / f"{run.outname}_pysph_in.npz"
        np.savez(inp, pos=snap.gas_pos(), vel=snap.gas_vel(), mass=snap.gas["mass"].astype(np.float64), h=h,
                 rho=snap.gas["rho"].astype(np.float64), u=u, box=np.asarray(run.scene["box"], dtype=float),
                 dim=dim, gamma=run.gamma, alpha=float(v["dConstAlpha"]), beta=float(v["dConstBeta"]),
                 kernel=KERNELS[int(v.get("iKernelType", 0))], kernel_factor=kernel_factor(float(v["nSmooth"]), dim),
                 t0=run.t0, t_end=run.t_end, cfl=cfl, dt=float(np.min(cfl * h / c)),
                 output_times=np.array([run.time_of(s) for s in run.output_steps()]), threads=run.threads)
        worker = folder / WORKER.name
        shutil.copyfile(WORKER, worker)  # PySPH's Python cannot import sphtest
        env = {"OMP_NUM_THREADS": str(max(1, run.threads))}
        # PySPH compiles its kernels into ~/.pysph first, silently: that is progress too.
        cache = Path(os.path.expanduser("~")) / ".pysph" / "source"
        return base.Plan(argv=[binary.path, worker.name, inp.name, run.outname], env=env, files=[inp, worker],
                         settings=self.settings(run), logs=[folder / f"{run.outname}_pysph.log"], watch=[cache])

    def _outputs(self, run: base.RunInput, folder: Path) -> list[tuple[int, Path, dict]]:
        steps = run.output_steps()
        found = []
        for path in sorted(folder.glob(f"{run.outname}_pysph_[0-9][0-9][0-9][0-9].npz")):
            with np.load(path) as data:
                t = float(data["time"])
            step = min(steps, key=lambda s: abs(run.time_of(s) - t))
            if abs(run.time_of(step) - t) <= 1e-6 * max(run.delta, abs(t)):
                found.append((step, path, t))
        return found

    def collect(self, run: base.RunInput, folder: Path) -> None:
        """PySPH's outputs as Tipsy snapshots ``<outname>.<step>`` (temperature from u with the scene's units)."""
        units = Units.from_dict(run.scene["units"])
        mu = float(run.values.get("dMeanMolWeight", 1.0))
        for step, path, t in self._outputs(run, folder):
            with np.load(path) as d:
                pos = np.column_stack([d["x"], d["y"], d["z"]])
                vel = np.column_stack([d["vx"], d["vy"], d["vz"]])
                snap = tipsy.gas_snapshot(t, d["m"], pos, vel, rho=d["rho"],
                                          temp=units.T_from_u(d["u"], run.gamma, mu), hsmooth=d["h"],
                                          byteorder="big" if run.values.get("bStandard", True) else "little")
            tipsy.write(folder / f"{run.outname}.{step:05d}", snap)

    def snapshots(self, run: base.RunInput, folder: Path) -> list[base.SnapshotRef]:
        wanted = set(run.output_steps())
        return [base.SnapshotRef(step, base.read_tipsy_time(path), path)
                for step, path in base.tipsy_steps(folder, run.outname).items() if step in wanted]

    def cost(self, run: base.RunInput, folder: Path) -> base.Cost:
        done = folder / f"{run.outname}_pysph_done.json"
        try:
            info = json.loads(done.read_text())
        except (OSError, ValueError):
            return base.Cost()
        steps = int(info["steps"])
        return base.Cost(steps=steps, particle_updates=steps * int(info["n"]), seconds=float(info["solve_seconds"]))


DRIVER = PySPH()
NAME = DRIVER.name
# The module interface every driver has (sphtest.codes).
describe, prepare, command, snapshots, read_snapshot, cost = DRIVER.interface()
