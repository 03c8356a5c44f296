"""A fake PySPH Python: answers the driver's probe, and runs the worker's protocol on sphtest's engine.

    fake_pysph.py -c PROBE                       -> PySPH, Cython, NumPy, Python versions
    fake_pysph.py pysph_worker.py IN.npz OUTNAME -> OUTNAME_pysph_NNNN.npz, OUTNAME_pysph.log, _done.json
"""
from __future__ import annotations

import json
import math
import sys
import time

import numpy as np

import fake_common
from sphtest.engine import EngineConfig

VOLUME = {1: 2.0, 2: math.pi, 3: 4.0 * math.pi / 3.0}
KERNELS = {"CubicSpline": 0, "WendlandQuintic": 1, "WendlandQuinticC4": 2, "WendlandQuinticC6": 3}


def main(argv: list) -> int:
    if argv[0] == "-c":
        print("1.0b2-fake\n3.0.0\n" + np.__version__ + "\n" + sys.version.split()[0])
        return 0
    inp, outname = argv[1], argv[2]
    ic = np.load(inp)
    dim = int(ic["dim"])
    fake_common.hang_or_crash("compiling")
    n_smooth = VOLUME[dim] * (2.0 * float(ic["kernel_factor"])) ** dim
    cfg = EngineConfig(dim=dim, box=tuple(float(b) for b in ic["box"]), kernel=KERNELS[str(ic["kernel"])],
                       n_smooth=n_smooth, alpha=float(ic["alpha"]), beta=float(ic["beta"]), gamma=float(ic["gamma"]),
                       eta_courant=float(ic["cfl"]), accel_step=False, rung_limiter=False, threads=1)
    log = open(f"{outname}_pysph.log", "w", buffering=1)
    log.write("# count time dt wall_seconds\n")
    steps = []
    start = time.perf_counter()

    def output(eng, index):
        st = eng.state()
        pos = np.zeros((eng.n, 3))
        vel = np.zeros((eng.n, 3))
        pos[:, :dim], vel[:, :dim] = st["pos"][:, :dim], st["vel"][:, :dim]
        np.savez(f"{outname}_pysph_{index:04d}.npz", x=pos[:, 0], y=pos[:, 1], z=pos[:, 2], vx=vel[:, 0],
                 vy=vel[:, 1], vz=vel[:, 2], rho=st["rho"], h=0.5 * st["fball"], u=st["u"], m=st["mass"],
                 time=st["time"])

    def step(k, rec, eng):
        steps.append(k)
        log.write(f"{k} {eng.time!r} {rec.dt_max!r} {time.perf_counter() - start:.6f}\n")

    t0, t_end = float(ic["t0"]), float(ic["t_end"])
    # Base steps that land on every output time (PySPH itself shortens its last step to each).
    marks = np.unique(np.concatenate([[t0], np.atleast_1d(ic["output_times"])]))
    dt = float(np.min(np.diff(marks))) / 10 if len(marks) > 1 else (t_end - t0) / 10
    fake_common.run(ic["pos"], ic["vel"], ic["mass"], ic["u"], cfg, t0, t_end, dt, ic["output_times"], output, step)
    with open(f"{outname}_pysph_done.json", "w") as fh:
        json.dump({"steps": len(steps), "n": int(len(ic["mass"])), "setup_seconds": 0.0,
                   "solve_seconds": time.perf_counter() - start, "pysph_version": "1.0b2-fake"}, fh)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
