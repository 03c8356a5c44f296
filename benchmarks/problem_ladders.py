"""The problems' ladders (Gresho vortex, Noh implosion, Kelvin-Helmholtz): metrics at every
snapshot, fitted convergence orders, the bound envelopes compare's presets use, and the
stability variants at several resolutions.

    python benchmarks/problem_ladders.py [--only gresho|noh-2d|noh-3d|kh|variants] [--out DIR]

Each run is a preset's IC as `sphtest ic` builds it, run by the built-in engine as
`sphtest run` runs it (every snapshot written), scored as `sphtest compare` scores it.
A finished run's records are kept (``DIR/runs/<name>.json``), so an interrupted
calibration continues; ``--rescore`` scores the kept snapshots again after a metric
changed. Writes ``DIR/problem_ladders.json`` and ``.md``: per problem the
metrics at the end time (KH: the last time each is judged, t = 1 for the mode) by
resolution with the least-squares order (err ~ N^-p, N the particles per axis), and per
metric the tightest power law in the resolution variable above every healthy snapshot,
times 1.5 (the rule of :mod:`sphtest.scoring.bounds`). For KH also the growth rate
fitted to ln M over 0.5 <= t <= 1 against linear theory's, and ``problem_ladders_kh.png``:
the reference run's density maps and every rung's M(t) against linear theory.
``--swift BINARY`` (a 2D SWIFT build): the scenes of ``SWIFT_RUNS`` run by SWIFT through its
driver and scored by compare, beside sphtest's run of the same IC with the same kernel.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import numpy as np  # noqa: E402

from sphtest.codes import builtin  # noqa: E402
from sphtest.io import scene as scenes, tipsy  # noqa: E402
from sphtest.io.atomic import write_text  # noqa: E402
from sphtest.problems import common, presets  # noqa: E402
from sphtest.scoring import score  # noqa: E402
from sphtest.scoring.snapshot import OutsideValidity  # noqa: E402
from sphtest.workflows.chart import fit_order  # noqa: E402

HERE = Path(__file__).resolve().parent
# (name, test, preset, resolution, parameter changes): the healthy runs first, then the
# stability variants at the sizes that justify their thresholds.
RUNS = {
    "gresho": [("gresho-ci", "gresho", "ci", 32, {})] + [
        (f"gresho-{n}", "gresho", "ladder", n, {}) for n in (32, 64, 128, 256)],
    "noh-2d": [("noh-ci", "noh", "ci", 64, {})] + [
        (f"noh-2d-{n}", "noh", "ladder-2d", n, {}) for n in (32, 64, 128, 256)],
    "noh-3d": [("noh-ci-3d", "noh", "ci-3d", 32, {})] + [
        (f"noh-3d-{n}", "noh", "ladder-3d", n, {}) for n in (24, 32, 48)],
    "kh": [("kh-ci", "kh", "ci", 96, {})] + [(f"kh-{n}", "kh", "ladder", n, {}) for n in (32, 96, 128, 192, 256)],
    "variants": [
        *[(f"gresho-ci-{n}-alpha1", "gresho", "ci", n, {"bSphBalsara": False}) for n in (32, 64)],
        ("gresho-ci-64", "gresho", "ci", 64, {}),
        ("gresho-128-alpha1", "gresho", "ladder", 128, {"bSphBalsara": False}),
        *[(f"noh-ci-{n}-cond", "noh", "ci", n, {"dSphConductivity": 1.0}) for n in (64, 128)],
        ("noh-ci-128", "noh", "ci", 128, {}),
        ("noh-2d-256-cond", "noh", "ladder-2d", 256, {"dSphConductivity": 1.0}),
        ("kh-128-cond", "kh", "ladder", 128, {"dSphConductivity": 1.0}),
    ],
}
# The metrics compare's presets bound (errors; the rest are values beside them).
BOUNDED = {"gresho": ("L1_vphi_binned", "L1_vphi", "kinetic_energy_loss", "vr_rms"),
           "noh": ("plateau_rho_err", "shock_radius_err", "L1_rho_radial", "centre_rho_dip", "centre_entropy_excess",
                   "energy_err"),
           "kh": ("amplitude_log_err", "mixing_gain", "energy_err")}
# KH: the window of the linear phase the growth rate is fitted over.
KH_FIT = (0.5, 1.0)
MARGIN = 1.5


def run_one(name, test, preset, resolution, changes, work: Path, cache: Path, threads: int,
            rescore: bool = False) -> dict:
    """Build, run and score one rung; its records (one per snapshot) are cached as JSON.

    ``rescore``: score a finished run's snapshots again (after a metric changed), not rerun it.
    """
    done = work / "runs" / f"{name}.json"
    if done.is_file() and not rescore:
        return json.loads(done.read_text())
    folder = work / name
    build = presets.resolve(test, preset, resolution=resolution)[0]
    if done.is_file():
        old = json.loads(done.read_text())
        wall, cpu = old["run_wall_seconds"], old["run_cpu_seconds"]
    else:
        ic = build.build(cache=cache)
        common.write_ic(folder / "ic", ic)
        par = builtin.prepare(folder / "ic", folder / "run", {**changes, "achOutName": "run"})
        settings = builtin.settings(par, {"achInFile": str(folder / "run" / "ic.tipsy"),
                                          "achOutName": str(folder / "run" / "run")}, threads=threads)
        start, cpu = time.perf_counter(), time.process_time()
        builtin.run(settings)
        wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    scene = scenes.load_scene(folder / "ic.json")
    records = []
    for step, path in sorted(builtin.snapshots(folder / "run", "run").items()):
        snap = tipsy.read(path)
        here = scenes.scene_for_snapshot(snap, scene, path)
        if here["elapsed"] <= 0:
            continue
        try:
            result = score.score_snapshot(snap, here)
        except OutsideValidity:
            continue
        records.append({"step": step, "time": here["elapsed"], "metrics": result.metrics,
                        "resolution": result.details.get("resolution"),
                        "unmeasurable": sorted(result.details.get("unmeasurable", {}))})
    out = {"name": name, "test": test, "preset": preset, "resolution": resolution, "dim": build.dim,
           "changes": changes, "n_particles": scene["n_particles"], "run_wall_seconds": wall,
           "run_cpu_seconds": cpu, "records": records}
    done.parent.mkdir(parents=True, exist_ok=True)
    write_text(done, json.dumps(out, indent=1, default=float))
    return out


# Scenes SWIFT runs as well: (name, test, preset, resolution, kernel changes). Its binaries
# here are built with the cubic spline only, so the Wendland C4 scenes (Gresho, KH) are run
# on the same IC with the cubic spline at 20 neighbours by both codes; Noh is the cubic
# spline already.
CUBIC = {"iKernelType": 0, "nSmooth": 20.0}
SWIFT_RUNS = (("kh-ci", "kh", "ci", 96, CUBIC), ("gresho-64", "gresho", "ladder", 64, CUBIC),
              ("noh-2d-64", "noh", "ladder-2d", 64, {}), ("noh-2d-128", "noh", "ladder-2d", 128, {}))


def swift_run(binary: str | None, name: str, test: str, preset: str, resolution: int, changes: dict, work: Path,
              cache: Path, threads: int) -> list[dict]:
    """The scene run by sphtest (with ``changes``) and by SWIFT (``sphtest run --code swift``), both
    scored as compare scores them; cached as the other runs. Without a binary, what is cached."""
    import subprocess

    out = [run_one(f"{name}-cubic", test, preset, resolution, changes, work, cache, threads)] if changes else []
    done = work / "runs" / f"{name}-swift.json"
    if not done.is_file() and binary:
        folder = work / f"{name}-swift"
        ic = presets.resolve(test, preset, resolution=resolution)[0].build(cache=cache)
        common.write_ic(folder / "ic", ic)
        par = builtin.prepare(folder / "ic", folder / "run", {**changes, "achOutName": "run"})
        env = {**os.environ, "SPHTEST_SWIFT": binary}
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "sphtest.cli", "run", par.name, "--code", "swift", "-q"],
                       cwd=par.parent, env=env, check=True)
        wall = time.perf_counter() - start
        snaps = sorted(str(p.name) for p in par.parent.glob("run_[0-9][0-9][0-9][0-9].hdf5"))
        subprocess.run([sys.executable, "-m", "sphtest.cli", "compare", *snaps, "--json", "compare.json"],
                       cwd=par.parent, env=env, stdout=subprocess.DEVNULL)
        scored = json.loads((par.parent / "compare.json").read_text())
        records = [{"step": k, "time": r["time"], "metrics": r["metrics"], "resolution": r.get("resolution"),
                    "unmeasurable": sorted(n["metric"] for n in r.get("not_judged") or [])} for k, r in enumerate(scored)
                   if r["time"] > 0 and r.get("metrics")]
        write_text(done, json.dumps({"name": f"{name}-swift", "test": test, "preset": preset,
                                     "resolution": resolution, "dim": ic.scene["dim"],
                                     "changes": {**changes, "code": "swift " + Path(binary).name},
                                     "n_particles": ic.scene["n_particles"], "run_wall_seconds": wall,
                                     "run_cpu_seconds": None, "records": records}, indent=1, default=float))
    if done.is_file():
        out.append(json.loads(done.read_text()))
    return out


def envelope(points, order_grid=np.arange(-1.0, 2.51, 0.05)):
    """The tightest law value * (x / x_min)^-order above every (x, |v|), times MARGIN.

    Tightest: the least total slack sum log(bound / |v|) over the points. Returns
    (value, order, span) or None without points.
    """
    pts = [(x, abs(v)) for x, v in points if x and v is not None and abs(v) > 0]
    if not pts:
        return None
    x, v = np.array(pts).T
    lo = float(x.min())
    best = None
    for p in order_grid:
        value = float(np.max(v * (x / lo) ** p))
        slack = float(np.sum(np.log(value * (x / lo) ** -p / v)))
        if best is None or slack < best[0] - 1e-12:
            best = (slack, value, float(p))
    _, value, p = best
    return _round_up(MARGIN * value), round(p, 2), (lo, float(x.max())), float(v.max())


def _round_up(value: float) -> float:
    digits = 1 - int(math.floor(math.log10(value)))
    return math.ceil(value * 10 ** digits) / 10 ** digits


def last_value(run: dict, metric: str):
    """The metric at the last snapshot where it was judged (None if never)."""
    return next((rec["metrics"].get(metric) for rec in reversed(run["records"])
                 if rec["metrics"].get(metric) is not None), None)


def kh_growth(run: dict):
    """(fitted rate of ln M over KH_FIT, linear theory's) of a KH run."""
    from sphtest.problems.kh import exact

    pts = [(rec["time"], rec["metrics"]["mode_amplitude"]) for rec in run["records"]
           if KH_FIT[0] - 1e-9 <= rec["time"] <= KH_FIT[1] + 1e-9 and rec["metrics"].get("mode_amplitude")]
    if len(pts) < 3:
        return None, None
    t, M = np.array(pts).T
    return float(np.polyfit(t, np.log(M), 1)[0]), exact.growth_rate()


def summarise(runs: list[dict]) -> dict:
    """Orders at the end time and bound envelopes over every snapshot, per problem and dimension."""
    out = {}
    for key in sorted({(r["test"], r["dim"]) for r in runs if not r["changes"]}):
        mine = [r for r in runs if (r["test"], r["dim"]) == key and not r["changes"]]
        ladder = sorted((r for r in mine if r["preset"].startswith(("ladder",))), key=lambda r: r["resolution"])
        metrics = BOUNDED[key[0]]
        orders = {}
        for m in metrics:
            pts = [(r["resolution"], last_value(r, m)) for r in ladder]
            pts = [(n, abs(e)) for n, e in pts if e is not None and e != 0]
            if len(pts) >= 2:
                fit = fit_order(*zip(*pts))
                orders[m] = {"order": fit.order, "r2": fit.r2, "points": pts}
        per = next(iter(mine[0]["records"][-1]["resolution"]))
        bounds = {}
        for m in metrics:
            env = envelope([(rec["resolution"][per], rec["metrics"].get(m)) for r in mine for rec in r["records"]])
            if env:
                bounds[m] = {"value": env[0], "per": per, "order": env[1], "span": env[2], "max": env[3]}
        if key[0] == "kh":
            growth = {r["name"]: kh_growth(r) for r in mine}
            pts = [(r["resolution"], abs(growth[r["name"]][0] / growth[r["name"]][1] - 1.0)) for r in ladder
                   if growth[r["name"]][0] is not None]
            if len(pts) >= 2:
                fit = fit_order(*zip(*pts))
                orders["growth_rate_err"] = {"order": fit.order, "r2": fit.r2, "points": pts}
        else:
            growth = {}
        out[f"{key[0]}-{key[1]}d"] = {"orders": orders, "bounds": bounds,
                                      "growth": {name: {"fitted": g[0], "linear": g[1]} for name, g in growth.items()},
                                      "runs": [{k: r[k] for k in ("name", "preset", "resolution", "n_particles",
                                                                  "run_cpu_seconds")} for r in mine]}
    return out


def markdown(runs: list[dict], summary: dict) -> str:
    lines = ["# Problem ladders", "",
             "Metrics at the end time (Gresho t = 1, Noh t = 0.6; KH: the last time each is judged, t = 1 for "
             "the mode, t = 2 for the rest) by resolution N (particles per axis); order: least-squares p in "
             "err ~ N^-p over the ladder. `None`: not measurable there.", ""]
    for key, s in summary.items():
        mine = sorted((r for r in runs if f"{r['test']}-{r['dim']}d" == key and not r["changes"]),
                      key=lambda r: (r["preset"] != "ci", r["resolution"]))
        metrics = list(s["bounds"])
        growth = s.get("growth") or {}
        extra = ["growth rate / linear"] if growth else []
        lines += [f"## {key}", "", "| run | N | cpu s | " + " | ".join(metrics + extra) + " |",
                  "|---|---|---|" + "---|" * (len(metrics) + len(extra))]
        for r in mine:
            cells = [_cell(last_value(r, m)) for m in metrics]
            if growth:
                g = growth.get(r["name"], {})
                cells.append(_cell(g["fitted"] / g["linear"]) if g.get("fitted") is not None else "None")
            lines.append(f"| {r['name']} | {r['n_particles']} | {r['run_cpu_seconds']:.0f} | " + " | ".join(cells) + " |")
        order_names = metrics + (["growth_rate_err"] if growth else [])
        lines.append("| order | | | " + " | ".join(
            f"{s['orders'][m]['order']:.2f}" if m in s["orders"] else "" for m in order_names) + " |")
        lines += ["", "Bounds (1.5 x the tightest power law above every snapshot of these runs):", ""]
        for m, b in s["bounds"].items():
            lines.append(f"- `{m}`: Scaled({b['value']:g}, \"{b['per']}\", {b['order']:g}, "
                         f"({b['span'][0]:.3g}, {b['span'][1]:.3g}))  # max {b['max']:.3g}")
        lines.append("")
    variants = [r for r in runs if r["changes"]]
    if variants:
        lines += ["## Stability variants", "", "| run | N | changes | metrics (last judged) |", "|---|---|---|---|"]
        shown = ("kinetic_energy_loss", "L1_vphi_binned", "centre_entropy_excess", "centre_rho_dip", "plateau_rho_err",
                 "shock_radius_err", "amplitude_log_err", "mixing_gain")
        for r in variants + [r for r in runs if not r["changes"] and r["name"] in ("gresho-ci-64", "noh-ci-128",
                                                                                    "noh-2d-64", "noh-2d-128", "kh-ci",
                                                                                    "kh-128")]:
            names = [k for k in r["records"][-1]["metrics"] if k in shown]
            cells = [f"{k} {_cell(last_value(r, k))}" for k in names]
            if r["test"] == "kh":
                fitted, linear = kh_growth(r)
                cells.append(f"growth rate / linear {_cell(None if fitted is None else fitted / linear)}")
            lines.append(f"| {r['name']} | {r['n_particles']} | {json.dumps(r['changes'])} | " + ", ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def kh_figure(runs: list[dict], work: Path, path: Path, times=(0.5, 1.0, 1.5, 2.0)) -> None:
    """The finest KH rung's density maps at ``times`` and every rung's M(t) against linear theory."""
    from sphtest.problems.kh.figures import series_figure

    ladder = sorted((r for r in runs if r["test"] == "kh" and r["preset"] == "ladder" and not r["changes"]),
                    key=lambda r: r["resolution"])
    if not ladder:
        return
    finest = ladder[-1]
    scene = scenes.load_scene(work / finest["name"] / "ic.json")
    maps = []
    for step, snap_path in sorted(builtin.snapshots(work / finest["name"] / "run", "run").items()):
        snap = tipsy.read(snap_path)
        here = scenes.scene_for_snapshot(snap, scene, snap_path)
        if any(abs(here["elapsed"] - t) < 1e-6 for t in times):
            maps.append(score.score_snapshot(snap, here))
    curves = [(f"{r['resolution']}^2", [rec["time"] for rec in r["records"]],
               [rec["metrics"]["mode_amplitude"] for rec in r["records"]]) for r in ladder[-4:]]
    series_figure(maps, curves, path, f"Kelvin-Helmholtz (McNally et al. 2012): {finest['resolution']}^2 density, "
                                      "the seeded mode against linear theory")


def _cell(v) -> str:
    return "None" if v is None else f"{v:.4g}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", action="append", choices=sorted(RUNS), help="these groups only (repeatable)")
    ap.add_argument("--out", type=Path, default=HERE / "results")
    ap.add_argument("--work", type=Path, default=Path("problem-ladders-work"), help="runs and their records")
    ap.add_argument("--cache", type=Path, default=None, help="glass cache (default $SPHTEST_CACHE or ~/.cache)")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--rescore", action="store_true", help="score the finished runs' snapshots again")
    ap.add_argument("--swift", help="a 2D SWIFT binary (cubic spline): SWIFT_RUNS run by it and by sphtest")
    args = ap.parse_args(argv)
    groups = args.only or list(RUNS)
    runs = []
    for group in RUNS:
        for spec in RUNS[group]:
            done = args.work / "runs" / f"{spec[0]}.json"
            if group in groups or done.is_file():
                print(f"{spec[0]} ...", file=sys.stderr, flush=True)
                runs.append(run_one(*spec, args.work, args.cache, args.threads, args.rescore and done.is_file()))
    for spec in SWIFT_RUNS:
        if args.swift or (args.work / "runs" / f"{spec[0]}-swift.json").is_file():
            print(f"{spec[0]} on SWIFT ...", file=sys.stderr, flush=True)
            runs += swift_run(args.swift, *spec, args.work, args.cache, args.threads)
    summary = summarise(runs)
    args.out.mkdir(parents=True, exist_ok=True)
    write_text(args.out / "problem_ladders.json", json.dumps({"summary": summary, "runs": runs}, indent=1,
                                                             default=float))
    write_text(args.out / "problem_ladders.md", markdown(runs, summary))
    if "kh" in groups:
        kh_figure(runs, args.work, args.out / "problem_ladders_kh.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
