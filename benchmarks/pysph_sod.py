"""PySPH's side of the peer benchmark: run a Sod IC handed over as .npz, write the final particles.

Runs inside the PySPH venv (not sphtest's Python); ``peers.py`` calls it as

    PYSPH_VENV/bin/python benchmarks/pysph_sod.py IN.npz OUT.npz

IN.npz: pos (N, 3), vel (N, 3), mass, h (PySPH's h = sphtest's fBall/2), u
(specific internal energy), box (3,), dim, gamma, alpha, beta, kernel_factor
(PySPH's h / (m/rho)^(1/dim)), t_end, cfl, dt (first step). The scheme is
PySPH's GasDScheme with ``adaptive_h_scheme='mpm'`` (Price's grad-h SPH:
h = kernel_factor (m/rho)^(1/dim) by iteration, Monaghan signal-velocity
viscosity alpha1/beta with the switches off, no conductivity), the CubicSpline
kernel (support 2h), the PEC integrator with one global adaptive time step
(cfl h / max signal speed), a periodic box: the pysph driver's own run
(``python/sphtest/codes/pysph_worker.py``, ``application``).

h0, the reference length of PySPH's convergence test |h_new - h| / h0, is set to
the IC's h: PySPH's integrator sets it at each step's start, but not before the
first evaluation, where an unset h0 (zero) never converges and the density group
runs to its cap of iterations.

OUT.npz: x, y, z, vx, vy, vz, rho, h, u, m, p, time, steps, setup_seconds
(PySPH's code generation and compilation), solve_seconds, cpu_seconds, pysph_version,
density_iterations (the density group's iterations in each evaluation, the first
being the IC's) and max_density_iterations (its cap).
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np


def main(inp: str, out: str) -> None:
    import pysph

    # The pysph driver's worker is PySPH's run of a sphtest IC; it runs in PySPH's Python without sphtest.
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "python" / "sphtest" / "codes"))
    from pysph_worker import application, in_ic_order

    ic = np.load(inp)
    counts = [0]  # density iterations per evaluation; the last entry is being counted
    app = application(ic, "pysph_sod", density_iterations=counts)
    start = time.perf_counter()
    app.setup(["--disable-output", "-q", "--no-openmp"])
    setup_seconds = time.perf_counter() - start
    start, cpu = time.perf_counter(), time.process_time()
    app.solve()
    solve_seconds, cpu_seconds = time.perf_counter() - start, time.process_time() - cpu
    pa = app.particles[0]  # ghosts are not in the array after solve
    get = lambda name: in_ic_order(pa, name)  # noqa: E731
    np.savez(out, x=get("x"), y=get("y"), z=get("z"), vx=get("u"), vy=get("v"), vz=get("w"), rho=get("rho"),
             h=get("h"), u=get("e"), m=get("m"), p=get("p"), time=app.solver.t, steps=app.solver.count,
             setup_seconds=setup_seconds, solve_seconds=solve_seconds, cpu_seconds=cpu_seconds,
             pysph_version=pysph.__version__, density_iterations=np.array(counts[:-1], dtype=np.int64),
             max_density_iterations=app.scheme.max_density_iterations)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: pysph_sod.py IN.npz OUT.npz")
    main(sys.argv[1], sys.argv[2])
