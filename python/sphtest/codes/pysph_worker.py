"""PySPH's side of the pysph driver: runs inside PySPH's own Python (it never imports sphtest).

    PYTHON pysph_worker.py IN.npz OUTNAME

IN.npz (written by sphtest.codes.pysph): pos, vel (N, 3), mass, h (PySPH's h =
sphtest's fBall/2), rho, u, box (3,), dim, gamma, alpha, beta, kernel (a class of
pysph.base.kernels), kernel_factor (h / (m/rho)^(1/dim)), t0, t_end, cfl, dt,
output_times, threads. :func:`application` is the PySPH run itself
(benchmarks/pysph_sod.py uses it too). The scheme is GasDScheme with ``adaptive_h_scheme='mpm'``
(Price's grad-h SPH), h0 set to h so the first density iteration converges, one
global adaptive time step, a periodic box centred on 0 (sphtest's own).

Writes OUTNAME_pysph.log (one line per step: count time dt wall seconds since the
solve began), PySPH's own outputs in OUTNAME_pysph_output/, and
OUTNAME_pysph_NNNN.npz per output time (x, y, z, vx, vy, vz, rho, h, u, m, time),
then OUTNAME_pysph_done.json (steps, setup and solve seconds, PySPH's version).
"""
from __future__ import annotations

import glob
import json
import os
import sys
import time

import numpy as np


def _get(ic, key, default):
    return ic[key] if key in getattr(ic, "files", ic) else default


def application(ic, fname: str, output_dir: str | None = None, density_iterations: list | None = None):
    """PySPH's Application running ``ic`` (the arrays above; kernel, t0, output_times optional), not set up yet.

    Particles carry ``sphtest_index`` (their row in ``ic``) so outputs come back in the IC's order.
    ``density_iterations`` (a list holding one 0), if given, collects the density group's
    iterations per evaluation; its last entry is the evaluation being counted.
    """
    from pysph.base import kernels
    from pysph.base.nnps import DomainManager
    from pysph.base.utils import get_particle_array
    from pysph.solver.application import Application
    from pysph.sph.scheme import GasDScheme

    dim = int(ic["dim"])
    box = np.asarray(ic["box"], dtype=float)
    pos, vel = np.asarray(ic["pos"], dtype=float), np.asarray(ic["vel"], dtype=float)
    kernel_class = getattr(kernels, str(_get(ic, "kernel", "CubicSpline")))
    times = [float(t) for t in np.atleast_1d(_get(ic, "output_times", []))]

    class FromSphtest(Application):
        def create_particles(self):
            fluid = get_particle_array(
                name="fluid", x=pos[:, 0], y=pos[:, 1], z=pos[:, 2], u=vel[:, 0], v=vel[:, 1], w=vel[:, 2],
                m=ic["mass"], h=ic["h"], rho=ic["rho"], e=ic["u"])
            self.scheme.setup_properties([fluid])
            # setup_properties leaves h0 at 0; the mpm iteration's test |h_new - h| / h0 then never passes.
            fluid.h0[:] = fluid.h[:]
            fluid.add_property("sphtest_index", type="int", data=np.arange(len(pos)))
            fluid.add_output_arrays(["sphtest_index"])
            return [fluid]

        def create_equations(self):
            groups = self.scheme.get_equations()
            if density_iterations is not None:
                # The density group calls its `pre` once an iteration; the next group's
                # `pre` once an evaluation, after the density converged (or gave up).
                counts = density_iterations
                groups[0].pre = lambda: counts.__setitem__(-1, counts[-1] + 1)
                groups[1].pre = lambda: counts.append(0)
            return groups

        def create_domain(self):
            kw = {}
            for axis, name in enumerate("xyz"[:dim]):
                kw[f"{name}min"], kw[f"{name}max"] = -0.5 * box[axis], 0.5 * box[axis]
                kw[f"periodic_in_{name}"] = True
            return DomainManager(**kw)

        def create_scheme(self):
            return GasDScheme(fluids=["fluid"], solids=[], dim=dim, gamma=float(ic["gamma"]),
                              kernel_factor=float(ic["kernel_factor"]), alpha1=float(ic["alpha"]), alpha2=0.0,
                              beta=float(ic["beta"]), adaptive_h_scheme="mpm", update_alpha1=False,
                              update_alpha2=False, has_ghosts=True)

        def configure_scheme(self):
            self.scheme.configure_solver(kernel=kernel_class(dim=dim), dt=float(ic["dt"]), tf=float(ic["t_end"]),
                                         adaptive_timestep=True, cfl=float(ic["cfl"]), pfreq=10 ** 9,
                                         output_at_times=times)

    kwargs = {"output_dir": output_dir} if output_dir else {}
    return FromSphtest(fname=fname, **kwargs)


def in_ic_order(pa, name: str) -> np.ndarray:
    """Property ``name`` of a (loaded or live) particle array, rows in the IC's order."""
    order = np.argsort(np.asarray(pa.get("sphtest_index")), kind="stable")
    return np.asarray(pa.get(name))[order]


def main(inp: str, outname: str) -> None:
    import pysph
    from pysph.solver.utils import load

    ic = np.load(inp)
    times = [float(t) for t in np.atleast_1d(ic["output_times"])]
    log = open(f"{outname}_pysph.log", "w", buffering=1)
    log.write("# count time dt wall_seconds\n")
    threads = int(ic["threads"])
    out_dir = f"{outname}_pysph_output"
    app = application(ic, f"{outname}_pysph", out_dir)
    start = time.perf_counter()
    app.setup(["-q", "-d", out_dir, "--openmp" if threads > 1 else "--no-openmp"])
    app.solver.t = float(ic["t0"])
    setup_seconds = time.perf_counter() - start
    solve_start = time.perf_counter()

    def logged(solver):
        # Called before the solver advances its clock: the step just taken ends at t + dt.
        log.write(f"{solver.count + 1} {float(solver.t + solver.dt)!r} {float(solver.dt)!r} "
                  f"{time.perf_counter() - solve_start:.6f}\n")

    app.solver.add_post_step_callback(logged)
    app.solve()
    solve_seconds = time.perf_counter() - solve_start
    index = 0
    for path in sorted(glob.glob(os.path.join(out_dir, f"{outname}_pysph_*.*")),
                       key=lambda p: int(p.rsplit("_", 1)[1].split(".")[0])):
        data = load(path)
        t = float(data["solver_data"]["t"])
        if not any(abs(t - want) <= 1e-9 * max(1.0, abs(want)) for want in times):
            continue
        pa = data["arrays"]["fluid"]
        arrays = {key: in_ic_order(pa, name) for key, name in
                  (("x", "x"), ("y", "y"), ("z", "z"), ("vx", "u"), ("vy", "v"), ("vz", "w"), ("rho", "rho"),
                   ("h", "h"), ("u", "e"), ("m", "m"))}
        np.savez(f"{outname}_pysph_{index:04d}.npz", time=t, **arrays)
        index += 1
    with open(f"{outname}_pysph_done.json", "w") as fh:
        json.dump({"steps": int(app.solver.count), "n": int(len(ic["mass"])), "setup_seconds": setup_seconds,
                   "solve_seconds": solve_seconds, "pysph_version": pysph.__version__}, fh)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: pysph_worker.py IN.npz OUTNAME")
    main(sys.argv[1], sys.argv[2])
