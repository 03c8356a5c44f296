"""`sphtest suite thesis` stage by stage: where the time goes, per particle, and on 16 cores.

    # the suite from an empty cache, in a folder outside the checkout (peak memory from time -v)
    /usr/bin/time -v sphtest suite thesis -o out 2> suite.err
    # threads scaling: a few steps of one of its runs on 1 and 2 threads, alternated
    PYTHONPATH=python python benchmarks/thesis_suite.py scaling out/sedov-3d-particle/ic.par --steps 5
    # the table (markdown) from the suite's records, the scaling and the load log
    PYTHONPATH=python python benchmarks/thesis_suite.py table out [--load load.txt]

The scaling gives the 2-thread speed-up S of the engine's steps (their own wall
seconds, load and writes excluded) and the serial fraction f = 2/S - 1 (Amdahl).
Projections from each stage's CPU seconds (which the other jobs on a shared machine
do not inflate the way they inflate wall time): a quiet 2-core machine takes
cpu (f + (1 - f)/2) for the engine's stages (ic, run), cpu for the serial ones
(compare, analytic, the Python between steps); a 16-core node cpu (f + (1 - f)/16).
Writes benchmarks/results/thesis_scaling.json and thesis_suite.json.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
# Stages whose work is the engine's (threaded); the others run in one Python thread.
THREADED = ("ic", "run")


def _sphtest(*args, cwd, threads):
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    if "sphtest" not in sys.modules:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT / "python"), env.get("PYTHONPATH")]))
    return subprocess.run([sys.executable, "-m", "sphtest.cli", *map(str, args)], cwd=cwd, env=env,
                          capture_output=True, text=True)


def engine_seconds(folder: Path, outname: str) -> float:
    lines = (folder / f"{outname}.steps.jsonl").read_text().splitlines()
    return sum(json.loads(ln)["wall_seconds"] for ln in lines if ln.strip())


def scaling(parfile: Path, steps: int, rounds: int) -> dict:
    """Engine seconds of ``steps`` steps on 1 and 2 threads, alternated ``rounds`` times."""
    parfile = parfile.resolve()
    infile = parfile.with_suffix(".tipsy")
    times = {1: [], 2: []}
    with tempfile.TemporaryDirectory(prefix="thesis-scaling-") as tmp:
        for r in range(rounds):
            for threads in ((1, 2) if r % 2 == 0 else (2, 1)):
                out = Path(tmp) / f"t{threads}"
                shutil.rmtree(out, ignore_errors=True)
                out.mkdir()
                proc = _sphtest("run", parfile, "--set", f"nSteps={steps}", "--set", f"achInFile='{infile}'",
                                "--set", "achOutName='s'", "--set", "iOutInterval=0", "--threads", threads,
                                "--quiet", cwd=out, threads=threads)
                if proc.returncode != 0:
                    sys.exit(f"scaling: sphtest run failed: {proc.stderr.strip().splitlines()[-1:]}")
                times[threads].append(engine_seconds(out, "s"))
                print(f"round {r + 1}: {threads} thread(s) {times[threads][-1]:.1f} s", file=sys.stderr)
    best = {t: min(v) for t, v in times.items()}
    speedup = best[1] / best[2]
    return {"parfile": f"{parfile.parent.name}/{parfile.name}", "steps": steps, "rounds": rounds, "engine_seconds": times,
            "speedup_2": speedup, "serial_fraction": max(0.0, min(1.0, 2.0 / speedup - 1.0)),
            "load_average": os.getloadavg()}


def _projected(stage: str, cpu: float, f: float, cores: int) -> float:
    return cpu * (f + (1.0 - f) / cores) if stage in THREADED else cpu


def load_range(path: Path | None) -> str:
    if not path or not path.is_file():
        return "not logged"
    one_min = [float(line.split()[1]) for line in path.read_text().splitlines() if len(line.split()) > 1]
    return f"{min(one_min):.1f}-{max(one_min):.1f} (median {sorted(one_min)[len(one_min) // 2]:.1f})"


def table(out_dir: Path, scaling_path: Path, load_path: Path | None) -> dict:
    if (out_dir / "summary.json").is_file():
        summary = json.loads((out_dir / "summary.json").read_text())
    else:  # a suite still running: the cases it finished
        summary = {"cases": [json.loads(p.read_text()) for p in sorted(out_dir.glob("*/record.json"))]}
    scale = json.loads(scaling_path.read_text()) if scaling_path.is_file() else None
    f = scale["serial_fraction"] if scale else 1.0
    rows = []
    for rec in summary["cases"]:
        n = rec.get("n_particles") or 0
        updates = (rec.get("cost") or {}).get("particle_steps")
        for stage, st in rec.get("stages", {}).items():
            wall, cpu = st["wall_seconds"], st["cpu_seconds"]
            rows.append({"case": rec["case"], "stage": stage, "n": n, "cached": st["cached"], "wall_s": wall,
                         "cpu_s": cpu, "peak_mb": st["max_rss_mb"],
                         "us_per_particle": 1e6 * wall / n if n else None,
                         "us_per_update": 1e6 * wall / updates if stage == "run" and updates else None,
                         "quiet_2core_s": _projected(stage, cpu, f, 2), "node_16core_s": _projected(stage, cpu, f, 16)})
    totals = {k: sum(r[k] for r in rows) for k in ("wall_s", "cpu_s", "quiet_2core_s", "node_16core_s")}
    return {"suite_wall_s": summary.get("wall_seconds"), "verdict": summary.get("verdict"), "rows": rows,
            "totals": totals, "scaling": scale, "load": load_range(load_path)}


def markdown(result: dict) -> str:
    head = ("case", "stage", "N", "wall s", "CPU s", "peak MB", "us wall / particle", "us / update",
            "quiet 2 cores s", "16 cores s")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in result["rows"]:
        lines.append("| " + " | ".join([
            r["case"], r["stage"] + (" (cached)" if r["cached"] else ""), str(r["n"]), f"{r['wall_s']:.1f}",
            f"{r['cpu_s']:.1f}", f"{r['peak_mb']:.0f}", "" if r["us_per_particle"] is None else f"{r['us_per_particle']:.1f}",
            "" if r["us_per_update"] is None else f"{r['us_per_update']:.2f}", f"{r['quiet_2core_s']:.1f}",
            f"{r['node_16core_s']:.1f}"]) + " |")
    t = result["totals"]
    lines.append(f"| **all** | | | **{t['wall_s']:.0f}** | {t['cpu_s']:.0f} | | | | **{t['quiet_2core_s']:.0f}** | "
                 f"**{t['node_16core_s']:.0f}** |")
    s = result["scaling"]
    if s:
        lines.append(f"\n2-thread speed-up {s['speedup_2']:.2f} (serial fraction {s['serial_fraction']:.2f}) over "
                     f"{s['steps']} steps of {Path(s['parfile']).parent.name}, load {s['load_average'][0]:.1f}; "
                     f"suite load average (1 min) {result['load']}.")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="what", required=True)
    sc = sub.add_parser("scaling", help="1- and 2-thread engine time of a short run")
    sc.add_argument("parfile", type=Path)
    sc.add_argument("--steps", type=int, default=5)
    sc.add_argument("--rounds", type=int, default=2)
    sc.add_argument("--json", type=Path, default=RESULTS / "thesis_scaling.json")
    tb = sub.add_parser("table", help="the stage table of a finished suite folder")
    tb.add_argument("out_dir", type=Path)
    tb.add_argument("--scaling", type=Path, default=RESULTS / "thesis_scaling.json")
    tb.add_argument("--load", type=Path, default=None, help="a log of /proc/loadavg lines (time first)")
    tb.add_argument("--json", type=Path, default=RESULTS / "thesis_suite.json")
    args = ap.parse_args()
    RESULTS.mkdir(parents=True, exist_ok=True)
    if args.what == "scaling":
        started = time.perf_counter()
        result = scaling(args.parfile, args.steps, args.rounds)
        result["wall_seconds"] = time.perf_counter() - started
        print(json.dumps(result, indent=1))
    else:
        result = table(args.out_dir, args.scaling, args.load)
        print(markdown(result))
    args.json.write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()
