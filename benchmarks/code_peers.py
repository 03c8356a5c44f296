"""The peer table through the code drivers: each code on the same IC, scored by `sphtest compare`.

    PYTHONPATH=python python benchmarks/code_peers.py --code-path BIN_DIR [--code-path VENV] [--work DIR]
    PYTHONPATH=python python benchmarks/code_peers.py --work DIR --table-only   # the table from earlier runs

Two scenes, each a `sphtest suite` case: the 1D Sod tube of the smoke suite (225
particles, t = 0.6) and the 3D tube of `ic sod --preset ci-3d` (18432 particles,
t = 0.6, benchmarks/suites/sod-ci3d.toml). Each runs first on the built-in engine
(the reference for the other codes' budgets), then with `sphtest suite --code X` on
every binary found for X (`--code-path`, `SPHTEST_<CODE>`, the config file, PATH)
that is built for the scene: two SWIFT builds (SPHENIX, Minimal) are two peers. One
thread each. A code whose run the scene's cost does not allow would be named in
``LEFT_OUT`` with its estimate instead; with its first density evaluation converging
(``h0`` set) PySPH runs the 3D tube to t = 0.6 in minutes.

Per row: the code's own steps and particle updates (from its logs), its seconds per
update (its own timers), the time to solution (the run's wall clock) and its CPU
time, the errors `compare` measures, the verdict against the suite's bounds. The
machine is shared: CPU / wall says how much of a core a run got.
Writes benchmarks/results/code_peers.json (and .md).
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import engine_throughput as et  # noqa: E402  (cpu_model)

RESULTS = HERE / "results"
SCENES = {  # name: (suite, case, the codes that run it)
    "sod-1d": ("smoke", "sod-1d", ("swift", "pysph")),
    "sod-3d-ci": (str(HERE / "suites" / "sod-ci3d.toml"), "sod-3d-ci", ("swift", "pkdgrav3", "pysph")),
}
# (scene, code): why the code does not run the scene (named in the table instead).
LEFT_OUT: dict = {}
METRICS = ("L1_rho", "L1_P", "L1_v", "shock_pos_err", "contact_pos_err", "plateau_P_err")


def sphtest(*argv, cwd: Path) -> subprocess.CompletedProcess:
    proc = subprocess.run([sys.executable, "-m", "sphtest.cli", *map(str, argv)], cwd=cwd, capture_output=True,
                          text=True)
    if proc.returncode != 0:  # a failed bound is exit 1 with its table written; anything else is said
        last = (proc.stderr.strip().splitlines() or ["(no message)"])[-1]
        print(f"  exit {proc.returncode}: {last}", flush=True)
    return proc


def peers_of(code: str, code_paths: list[str]) -> list[tuple]:
    """(label, path, Binary) of every usable binary of ``code``; a SWIFT label carries its build's scheme."""
    from sphtest import codes

    found = [b for b in codes.get(code).DRIVER.find(code_paths) if b.problem is None]
    out = []
    for b in found:
        scheme = b.build.get("hydro")
        label = f"{code} {scheme}" if code == "swift" and scheme else code
        out.append((label, b.path, b))
    return out


def fits(code: str, binary, scene_dim: int, gamma_text: str) -> bool:
    if code != "swift":
        return True
    return binary.build.get("dimension") == scene_dim and binary.build.get("adiabatic_index") == gamma_text


SCENE_BUILD = {"sod-1d": (1, "7/5"), "sod-3d-ci": (3, "7/5")}


def run_all(work: Path, code_paths: list[str]) -> None:
    work.mkdir(parents=True, exist_ok=True)
    for scene, (suite, case, others) in SCENES.items():
        reference = work / scene / "builtin"
        if not (reference / "results.csv").exists():
            print(f"{scene}: builtin ...", flush=True)
            sphtest("suite", suite, "--case", case, "-o", reference, "--threads", "1", "-q", cwd=work)
        for code in others:
            if (scene, code) in LEFT_OUT:
                continue
            for label, path, binary in peers_of(code, code_paths):
                if not fits(code, binary, *SCENE_BUILD[scene]):
                    continue
                out = work / scene / label.replace(" ", "-")
                if (out / "results.csv").exists():
                    continue
                print(f"{scene}: {label} ({path}) ...", flush=True)
                sphtest("suite", suite, "--case", case, "--code", code, "--code-path", path, "--reference", reference,
                        "--threads", "1", "-o", out, "-q", cwd=work)


def _number(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def collect(work: Path) -> list[dict]:
    rows = []
    for scene, (_, case, _) in SCENES.items():
        for folder in sorted((work / scene).glob("*/results.csv"), key=lambda p: (p.parent.name != "builtin",
                                                                               p.parent.name)):
            with open(folder, newline="") as fh:
                row = next((r for r in csv.DictReader(fh) if r["case"] == case), None)
            if row is None:
                continue
            run_json = next(folder.parent.glob(f"{case}/*.run.json"), None)
            record = json.loads(run_json.read_text()) if run_json else {}
            label = folder.parent.name.replace("-", " ")
            wall, cpu = _number(row.get("wall_seconds")), _number(row.get("cpu_seconds"))
            rows.append({
                "scene": scene, "code": label if label != "builtin" else "sphtest",
                "version": row.get("code_version") or "", "build": row.get("code_build") or "",
                "binary": Path(record["binary"]).name if record.get("binary") else "",
                "n": int(float(row["n_particles"])) if row.get("n_particles") else None,
                "t_end": _number(row.get("time")), "verdict": row["verdict"], "reason": row.get("error") or "",
                "steps": _number(row.get("steps")), "updates": _number(row.get("particle_steps")),
                "us_per_update": (_number(row.get("seconds_per_update")) or 0) * 1e6 or None,
                "wall_s": wall, "cpu_s": cpu, "core_share": cpu / wall if wall and cpu else None,
                "cpu_us_per_update": cpu / updates * 1e6 if cpu and (updates := _number(row.get("particle_steps")))
                else None,
                **{m: _number(row.get(m)) for m in METRICS},
            })
        for (left_scene, code), why in LEFT_OUT.items():
            if left_scene == scene:
                rows.append({"scene": scene, "code": code, "verdict": "not run", "reason": why})
    return rows


def _fmt(value, digits=3):
    if value is None or value == "":
        return "—"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def markdown(rows: list[dict], meta: dict) -> str:
    head = ["scene", "N", "t", "code", "version", "steps", "updates", "us/update", "CPU us/update",
            "time to solution s", "CPU s", "CPU/wall", *METRICS, "verdict"]
    lines = ["# Peers through the code drivers", "",
             f"sphtest {meta['commit']}, one thread per run, {meta['cpu']}, load {meta['load']} at the start. "
             "Each code gets the same IC and is scored by `sphtest compare`; `us/update` is the code's own "
             "seconds over its own particle updates and `CPU us/update` the run's CPU time over them, "
             "`time to solution` the run's wall clock (the host is shared: CPU/wall is the share of a core the "
             "run got, and the CPU columns are the ones to compare; they include each process's start-up, "
             "which dominates the 1D tube's).", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        if r["verdict"] == "not run":
            lines.append(f"| {r['scene']} | | | {r['code']} | | | | | | | | | " + "| " * len(METRICS)
                         + f"not run: {r['reason']} |")
            continue
        cells = [r["scene"], _fmt(r["n"]), _fmt(r["t_end"]), r["code"], r["version"], _fmt(r["steps"]),
                 _fmt(r["updates"]), _fmt(r["us_per_update"]), _fmt(r["cpu_us_per_update"]), _fmt(r["wall_s"]), _fmt(r["cpu_s"]),
                 _fmt(r["core_share"], 2), *[_fmt(r[m], 4) for m in METRICS],
                 r["verdict"] + (f": {r['reason']}" if r["reason"] else "")]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--code-path", action="append", default=[], help="binaries or folders of them (repeatable)")
    ap.add_argument("--work", type=Path, default=None, help="folder of the runs (kept) [default: a temporary one]")
    ap.add_argument("--table-only", action="store_true", help="only write the table from --work's runs")
    args = ap.parse_args(argv)
    work = (args.work or Path(tempfile.mkdtemp(prefix="sphtest-code-peers-"))).resolve()
    meta_path = work / "meta.json"  # the runs' commit, host and load, for a later --table-only
    if args.table_only:
        meta = json.loads(meta_path.read_text())
    else:
        load = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=HERE, capture_output=True, text=True)
        meta = {"commit": commit.stdout.strip() or "unknown", "cpu": et.cpu_model(),
                "load": f"{load:.1f}" if load is not None else "?", "date": time.strftime("%Y-%m-%d")}
        run_all(work, args.code_path)
        meta_path.write_text(json.dumps(meta) + "\n")
    rows = collect(work)
    if not rows:  # every run failed (said above): the last table stays
        print(f"code_peers: no run in {work} gave a row; results/code_peers.* not written", file=sys.stderr)
        return 1
    from sphtest.io import atomic
    RESULTS.mkdir(exist_ok=True)
    atomic.write_text(RESULTS / "code_peers.json", json.dumps({"meta": meta, "rows": rows}, indent=1) + "\n")
    atomic.write_text(RESULTS / "code_peers.md", markdown(rows, meta))
    print(markdown(rows, meta))
    return 0


if __name__ == "__main__":
    sys.exit(main())
