"""sphtest against PySPH on the same Sod ICs, timed and scored in the same run.

    SPHTEST_PYSPH_PYTHON=VENV/bin/python PYTHONPATH=python python benchmarks/peers.py [--quick]
    PYTHONPATH=python python benchmarks/peers.py --python VENV/bin/python

PySPH lives in its own venv (``python -m venv VENV && VENV/bin/pip install pysph
numpy``), named by ``--python`` or ``SPHTEST_PYSPH_PYTHON``; when neither is set,
or PySPH does not import there, this says why and skips.

Both codes get the same particles (positions, masses, u, and h = sphtest's
fBall/2 from the IC's density pass), the cubic spline, the same neighbour number
(PySPH's kernel_factor from nSmooth), the same viscosity (alpha, beta: the
thesis's 1.5 and 3), the same Courant number and final time, a periodic box,
one thread each. Both final states become Tipsy snapshots (temp from u with the
scene's units, hsmooth = h) scored by ``sphtest compare``'s own function. Beside
the cost per update stand the updates and the wall and CPU time each code took to
reach the same time: the codes take different steps. PySPH's first density
evaluation must converge (its iteration count is reported; at its cap the run
is flagged and left out of the ratios).
Writes benchmarks/results/peers.json (and .md).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import engine_throughput as et  # noqa: E402  (its scenes import finds sphtest: installed, else this checkout)
import scenes  # noqa: E402
from sphtest.io import tipsy  # noqa: E402
from sphtest.io.units import Units  # noqa: E402

PYTHON_VARIABLE = "SPHTEST_PYSPH_PYTHON"
INSTALL_HINT = ("python -m venv VENV && VENV/bin/pip install pysph numpy, then "
                f"{PYTHON_VARIABLE}=VENV/bin/python or --python VENV/bin/python")
RESULTS = HERE / "results"
SCORED = ("L1_rho", "L1_P", "L1_v", "shock_pos_err", "contact_pos_err", "plateau_rho_err")


def pysph_status(python: str | None = None) -> dict:
    """Whether PySPH imports in ``python``: {available, python, version | reason}."""
    python = python or os.environ.get(PYTHON_VARIABLE)
    if not python:
        return {"available": False, "python": None,
                "reason": f"no PySPH venv named (neither --python nor {PYTHON_VARIABLE}); expected {INSTALL_HINT}"}
    if not Path(python).exists():
        return {"available": False, "python": python,
                "reason": f"{python}: not found; expected a venv with PySPH ({INSTALL_HINT})"}
    try:
        proc = subprocess.run([python, "-c", "import pysph, pysph.sph.scheme; print(pysph.__version__)"],
                              capture_output=True, text=True, timeout=300)
    except (OSError, subprocess.SubprocessError) as err:
        return {"available": False, "python": python, "reason": f"{python}: {err}"}
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or [f"exit {proc.returncode}"])[-1]
        return {"available": False, "python": python, "reason": f"{python}: import pysph failed: {last}"}
    return {"available": True, "python": python, "version": proc.stdout.strip()}


def kernel_factor(n_smooth: float, dim: int) -> float:
    """PySPH's h / (m/rho)^(1/dim) giving sphtest's nSmooth with the cubic spline (support 2h both).

    sphtest: V_dim(fBall) n = nSmooth with fBall = 2h; so h n^(1/dim) = (nSmooth / V_dim(1))^(1/dim) / 2.
    """
    unit_volume = {1: 2.0, 2: math.pi, 3: 4.0 * math.pi / 3.0}[dim]
    return 0.5 * (n_smooth / unit_volume) ** (1.0 / dim)


def pysph_input(scene: scenes.Scene, t_end: float) -> dict:
    """The arrays PySPH's side reads (see pysph_sod.py)."""
    gas = scene.ic.snapshot.gas
    p = scene.params
    gamma = float(p["dConstGamma"])
    h = np.asarray(gas["hsmooth"], dtype=np.float64)              # = fBall/2 of the IC's density pass
    c = np.sqrt(gamma * (gamma - 1.0) * scene.u)
    cfl = float(p["dEtaCourant"])
    return {"pos": scene.ic.snapshot.gas_pos(), "vel": np.zeros((scene.n, 3)), "mass": scene.mass,
            "h": h, "rho": np.asarray(gas["rho"], dtype=np.float64), "u": scene.u,
            "box": np.array([p["dxPeriod"], p["dyPeriod"], p["dzPeriod"]], dtype=np.float64), "dim": scene.dim,
            "gamma": gamma, "alpha": float(p["dConstAlpha"]), "beta": float(p["dConstBeta"]),
            "kernel_factor": kernel_factor(float(p["nSmooth"]), scene.dim), "t_end": float(t_end),
            "cfl": cfl, "dt": float(np.min(cfl * h / c))}


def run_pysph(scene: scenes.Scene, t_end: float, workdir: Path, python: str) -> dict:
    """PySPH on the scene's IC to ``t_end`` (one thread): final arrays and timing."""
    inp, out = workdir / f"{scene.name}-pysph-in.npz", workdir / f"{scene.name}-pysph-out.npz"
    np.savez(inp, **pysph_input(scene, t_end))
    load_before = et.load_average()
    env = dict(os.environ, OMP_NUM_THREADS="1")
    start = time.perf_counter()
    proc = subprocess.run([python, str(HERE / "pysph_sod.py"), str(inp), str(out)], capture_output=True,
                          text=True, env=env, cwd=workdir)
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        return {"error": (proc.stderr.strip().splitlines() or [f"exit {proc.returncode}"])[-1]}
    res = dict(np.load(out))
    steps = int(res["steps"])
    solve = float(res["solve_seconds"])
    iterations = [int(x) for x in res["density_iterations"]]
    cap = int(res["max_density_iterations"])
    return {"arrays": res, "time": float(res["time"]), "steps": steps, "setup_seconds": float(res["setup_seconds"]),
            "solve_seconds": solve, "cpu_seconds": float(res["cpu_seconds"]), "process_seconds": wall,
            "particle_steps": steps * scene.n, "particle_updates": steps * scene.n,
            "us_per_particle_step": 1e6 * solve / (steps * scene.n), "version": str(res["pysph_version"]),
            "first_density_iterations": iterations[0] if iterations else None,
            "max_density_iterations": max(iterations) if iterations else None, "density_iteration_cap": cap,
            "first_density_converged": bool(iterations) and iterations[0] < cap,
            "load_before": load_before, "load_after": et.load_average()}


def run_sphtest(scene: scenes.Scene, t_end: float, threads: int = 1) -> dict:
    """sphtest's engine on the same IC to ``t_end`` (a whole number of base steps)."""
    n_steps = max(1, round(t_end / scene.dDelta))
    load_before = et.load_average()
    eng = scene.engine(threads)
    start, cpu = time.perf_counter(), time.process_time()
    records = [eng.step(scene.dDelta) for _ in range(n_steps)]
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    step_wall = sum(r.wall_seconds for r in records)
    updates = sum(r.particle_updates for r in records)
    state = eng.state()
    return {"state": state, "time": eng.time, "steps": n_steps, "substeps": sum(r.substeps for r in records),
            "solve_seconds": wall, "step_seconds": step_wall, "cpu_seconds": cpu, "particle_updates": updates,
            "us_per_update": 1e6 * step_wall / updates, "threads": threads,
            "load_before": load_before, "load_after": et.load_average()}


def snapshot(time_code: float, mass, pos, vel, rho, u, h, scene: scenes.Scene):
    """A Tipsy snapshot of final particles: temp from u with the scene's units, hsmooth = h (= fBall/2)."""
    sc = scene.ic.scene
    units = Units.from_dict(sc["units"])
    temp = units.T_from_u(np.asarray(u, dtype=np.float64), sc["gamma"], sc["mean_molecular_weight"])
    return tipsy.gas_snapshot(time_code, mass, pos, vel=vel, rho=rho, temp=temp, hsmooth=h, byteorder="big")


def score(snap, scene: scenes.Scene, path: Path) -> dict:
    """Metrics of ``snap`` as ``sphtest compare`` computes them (written to ``path`` first)."""
    from sphtest.commands.compare import compare_snapshot
    tipsy.write(path, snap, byteorder="big")
    record, _ = compare_snapshot(path, dict(scene.ic.scene, sidecar=f"{scene.name} (benchmarks/scenes.py)"),
                                 None, {})
    return {"metrics": {k: record["metrics"].get(k) for k in SCORED}, "verdict": record["verdict"],
            "failed": record["failed"], "preset": record["preset"]}


def compare_scene(kind: str, scene: scenes.Scene, t_end: float, workdir: Path, python: str) -> dict:
    """Both codes on one IC: timing, ratio and scores."""
    out = {"scene": scene.name, "scene_kind": kind, "description": scene.description, "n": scene.n,
           "t_end": t_end, "n_smooth": scene.params["nSmooth"],
           "kernel_factor": kernel_factor(float(scene.params["nSmooth"]), scene.dim),
           "alpha": scene.params["dConstAlpha"], "beta": scene.params["dConstBeta"],
           "courant": scene.params["dEtaCourant"]}
    ours = run_sphtest(scene, t_end)
    st = ours.pop("state")
    try:
        ours.update(score(snapshot(ours["time"], st["mass"], st["pos"], st["vel"], st["rho"], st["u"],
                                   st["fball"] / 2.0, scene), scene, workdir / f"{scene.name}-sphtest.tipsy"))
    except Exception as err:  # a score failure must not hide the timing
        ours["score_error"] = str(err)
    out["sphtest"] = ours
    theirs = run_pysph(scene, ours["time"], workdir, python)
    if "error" not in theirs:
        a = theirs.pop("arrays")
        pos = np.stack([a["x"], a["y"], a["z"]], axis=1)
        vel = np.stack([a["vx"], a["vy"], a["vz"]], axis=1)
        try:
            theirs.update(score(snapshot(theirs["time"], a["m"], pos, vel, a["rho"], a["u"], a["h"], scene), scene,
                                workdir / f"{scene.name}-pysph.tipsy"))
        except Exception as err:
            theirs["score_error"] = str(err)
        if theirs["first_density_converged"]:  # else its cost is its iteration cap's, not PySPH's
            out["ratio"] = theirs["us_per_particle_step"] / ours["us_per_update"]
            out["wall_ratio"] = theirs["solve_seconds"] / ours["step_seconds"]
            out["updates_ratio"] = theirs["particle_updates"] / ours["particle_updates"]
            out["cpu_ratio"] = theirs["cpu_seconds"] / ours["cpu_seconds"]
    out["pysph"] = theirs
    return out


def run(quick: bool = False, python: str | None = None, keep: Path | None = None) -> dict:
    """Both Sod ICs on both codes; a skip record (with the reason) when PySPH is not there."""
    status = pysph_status(python)
    # The results name the interpreter, not where it lives on this machine.
    result = {"pysph": dict(status, python="PySPH venv's python" if status.get("python") else None), "scenes": []}
    if not status["available"]:
        print(f"peers: skipped PySPH: {status['reason']}", file=sys.stderr)
        return result
    # Both tubes to their scenes' end time (the thesis's t = 1; PySPH takes ~260 steps
    # of ~100 us a particle on the 3D tube: minutes). Before h0 was set, PySPH's first
    # density evaluation ran to its 250-iteration cap, and the 3D tube stopped at t = 0.05.
    plan = [("sod1d", scenes.sod_1d(800), 0.2 if quick else 1.0),
            ("sod3d", scenes.sod_tube_3d(64), 0.05 if quick else 1.0)]
    with tempfile.TemporaryDirectory(prefix="sphtest-peers-") as tmp:
        workdir = Path(keep) if keep else Path(tmp)
        workdir.mkdir(parents=True, exist_ok=True)
        for kind, scene, t_end in plan:
            row = compare_scene(kind, scene, t_end, workdir, status["python"])
            result["scenes"].append(row)
            print(markdown({"pysph": status, "scenes": [row]}), file=sys.stderr, flush=True)
    return result


def _g(x, fmt="{:.3g}"):
    return "—" if x is None else fmt.format(x)


def markdown(peers: dict) -> str:
    """A table of both codes per scene: cost per update, updates and time to the same end time, scores."""
    status = peers["pysph"]
    if not status["available"]:
        return f"PySPH skipped: {status['reason']}"
    lines = [f"PySPH {status['version']} (GasDScheme mpm, CubicSpline, PEC, global adaptive dt), one thread each; "
             "both from the same IC to the same time, scored by `sphtest compare` in the scene's window.", "",
             "| scene | N | t_end | code | steps | updates | us/update | time to solution s | CPU s | L1 rho | L1 P "
             "| L1 v | shock pos err (h_L) | checks failed (preset) | density iterations: first, max (cap) | load |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for row in peers["scenes"]:
        for code in ("sphtest", "pysph"):
            r = row.get(code, {})
            if "error" in r:
                lines.append(f"| {row['scene']} | {row['n']} | {row['t_end']:g} | {code} | error: {r['error']} |"
                             + " |" * 11)
                continue
            m = r.get("metrics", {})
            if code == "sphtest":
                steps, us, secs, iters = f"{r['steps']} ({r['substeps']} substeps)", r["us_per_update"], r["step_seconds"], "—"
            else:
                steps, us, secs = str(r["steps"]), r["us_per_particle_step"], r["solve_seconds"]
                iters = (f"{r['first_density_iterations']}, {r['max_density_iterations']} ({r['density_iteration_cap']})"
                         + ("" if r["first_density_converged"] else " **first not converged**"))
            lines.append(f"| {row['scene']} | {row['n']} | {row['t_end']:g} | {code} | {steps} | {r['particle_updates']} "
                         f"| {us:.3g} | {secs:.3g} | {_g(r.get('cpu_seconds'))} "
                         f"| {_g(m.get('L1_rho'))} | {_g(m.get('L1_P'))} | {_g(m.get('L1_v'))} "
                         f"| {_g(m.get('shock_pos_err'))} | {checks_failed(r)} | {iters} "
                         f"| {r['load_before'][0]:.1f} |")
        if "ratio" in row:
            lines.append(f"| {row['scene']} | | | **PySPH / sphtest** | | {row['updates_ratio']:.3g}x "
                         f"| **{row['ratio']:.3g}x** | **{row['wall_ratio']:.3g}x** | {_g(row.get('cpu_ratio'))}x |"
                         + " |" * 7)
    lines += ["", "The checks are the presets' bounds (`sphtest/scoring/score.py`), fitted on sphtest's own ladders "
              "at their end times. Read the metrics across the two rows of a scene; the checks say where each "
              "run sits against sphtest's bounds. Time to solution is the wall time of the steps (PySPH's code "
              "generation apart); updates are particles advanced through a step (PySPH: every particle every step)."]
    return "\n".join(lines)


def checks_failed(r: dict, shown: int = 3) -> str:
    """The preset checks a scored run failed, the first few by name: 'none (sod-1d)', 'L1_rho, L1_P +2 (sod-3d)'."""
    if "verdict" not in r:
        return r.get("score_error", "—")
    failed = r.get("failed", [])
    names = ", ".join(failed[:shown]) + (f" +{len(failed) - shown}" if len(failed) > shown else "")
    return f"{names or 'none'} ({r.get('preset', '?')})"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="shorter end times (1D: 0.2, 3D: 0.05 instead of 1.0)")
    ap.add_argument("--python", default=None, help=f"the PySPH venv's python (default: ${PYTHON_VARIABLE})")
    ap.add_argument("--keep", default=None, help="keep ICs and final snapshots in this folder")
    ap.add_argument("--out", default=str(RESULTS / "peers"), help="PREFIX for PREFIX.json and PREFIX.md")
    args = ap.parse_args(argv)
    from sphtest.io import atomic
    result = {"machine": et.machine_info(), **run(args.quick, args.python, args.keep)}
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic.write_text(out.with_suffix(".json"), json.dumps(result, indent=1, default=str) + "\n")
    atomic.write_text(out.with_suffix(".md"), "# sphtest vs PySPH\n\n" + markdown(result) + "\n")
    print(markdown(result))


if __name__ == "__main__":
    main()
