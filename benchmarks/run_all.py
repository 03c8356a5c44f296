"""Every benchmark in one command: engine throughput, the performance issue's scenes, the peer.

    PYTHONPATH=python python benchmarks/run_all.py [--quick] [--peers] [--threads 1 2] [--repeats 3]

Each case runs in its own process (peak memory is its own): one warm-up base step,
then ``--repeats`` timed windows; the tables give the median and the spread
(max - min over the median) of each figure. ``--quick`` drops the 64^3 cases and
times one base step a window. ``--peers`` adds PySPH on the same 1D and 3D Sod ICs
(``benchmarks/peers.py``; needs a PySPH venv, see the README). The goals that are
ratios (the 2-thread speed-up, O(N) flatness) are measured again with their cases
alternated in one process, a window of each in turn, and taken within each round:
on a shared VM the host's speed drifts by tens of percent between separate runs. The
1D tube times 15 windows (its windows are short). Beside the speed-up goal stand the
ratios of 7 pairs of 1- and 2-thread tube processes run back to back. The contention
round times the tube's 1- and 2-thread windows again beside a busy loop pinned to
one core (the goal: 2 threads still faster than 1).

Writes benchmarks/results/latest.json and latest.md (commit, CPU, cores, load).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import statistics
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import engine_throughput as et  # noqa: E402  (its scenes import finds sphtest: installed, else this checkout)
import scenes  # noqa: E402

# Goals of the performance issue, and the figures published there for other codes.
GOALS = {
    "sod3d_us_1thread": 1.5,        # <= us per particle update, 3D tube ~48 neighbours, 1 thread
    "sod3d_vs_swift": 0.5,          # <= sphtest's CPU us/update over SWIFT's, same IC (code_peers.py)
    "sod3d_speedup_2threads": 1.8,  # >= 1-thread time / 2-thread time
    "sod3d_speedup_busy_core": 1.1,  # >= the same beside a busy loop pinned to one core
    "sod3d_vs_pysph": 15.0,         # >= PySPH us/particle-step / sphtest us/update, same IC, same run
    "sod1d_us": 0.9,                # <= us per particle update, 1D Sod 800 + 100
    "on_flatness": 0.30,            # cost per update from 16^3 to 64^3 within 30 %
    "blast128_bytes": 600,          # <= the engine's bytes per particle on the thesis's 128^3 blast
}
REFERENCE = {
    "SWIFT": {"sod3d_us_1thread": 6.0, "sod3d_us_2threads": 3.3, "sod1d_us": 0.9},
    "loops": {"sod3d_us_1thread": "1.1-1.3"},  # the density and force loops alone (a microbenchmark)
    "PySPH 1.0b2": {"sod3d_us_per_particle_step": 82.0, "sod1d_us_per_particle_step": 3.4,
                    "sod1d_particles": 720},
}


def plan(quick: bool, threads, repeats: int) -> list:
    """(group, kind, size, nSmooth, threads, steps per window, windows) of every engine case."""
    big = not quick
    steps3d, steps1d = (1, 5) if quick else (2, 10)
    # The 1D tube's window is 0.1 s: three of them are a sample of the host's speed,
    # not of the engine's (0.91 us against 0.64 for the same work in the next row of
    # one run). Fifteen cost 2 s.
    windows1d = repeats if quick else max(repeats, 15)
    rows = []
    for side in (16, 32) + ((64,) if big else ()):
        for ns in (32.0, 64.0):
            for t in threads:
                rows.append(("throughput", "lattice", side, ns, t, steps3d, repeats))
    for t in threads:
        rows.append(("sod3d", "sod3d", 64, 48.0, t, steps3d, repeats))
    for t in threads:
        rows.append(("sod1d", "sod1d", 800, None, t, steps1d, windows1d))
    for side in (32,) + ((64,) if big else ()):
        for t in threads:
            rows.append(("sedov3d", "sedov3d", side, 32.0, t, steps3d, repeats))
    return rows


def alternated_plan(quick: bool, threads) -> list:
    """([(kind, size, nSmooth, threads)], steps per window, rounds) of each alternated run:
    the cases whose ratio is a goal, measured in turn in one process."""
    out = []
    if 1 in threads and 2 in threads:
        # 15 rounds: the host's speed changes within seconds, and rounds of the tube
        # are cheap (about 0.7 s); their ratios spread by 0.5.
        out.append(([("sod3d", 64, 48.0, 1), ("sod3d", 64, 48.0, 2)], 2 if quick else 4, 3 if quick else 15))
    sides = (16, 32) if quick else (16, 32, 64)
    out.append(([("lattice", side, 32.0, 1) for side in sides], 1 if quick else 2, 3 if quick else 9))
    return out


def contention_plan(quick: bool, threads) -> list:
    """The tube's 1- against 2-thread group again, beside a busy loop pinned to one core."""
    if not (1 in threads and 2 in threads):
        return []
    return [([("sod3d", 64, 48.0, 1), ("sod3d", 64, 48.0, 2)], 2 if quick else 4, 3 if quick else 9)]


def tube_process_pairs(pairs: int, steps: int, repeats: int) -> list:
    """The tube on 1 and then 2 threads (the order swapped every other pair), each in a
    fresh process, back to back: the 2-thread speed-up of a run as a user runs it, from
    pairs seconds apart. A check on the alternation, where a 2-thread engine once ran
    ~5 % slower beside a 1-thread one than beside another 2-thread engine."""
    out = []
    for k in range(pairs):
        got = {}
        for t in ((1, 2) if k % 2 == 0 else (2, 1)):
            row = et.measure_in_subprocess("sod3d", 64, 48.0, t, steps=steps, repeats=repeats)
            got[t] = None if "error" in row else row["us_per_update"]["median"]
        pair = {"us_1thread": got[1], "us_2threads": got[2]}
        if got[1] and got[2]:
            pair["ratio"] = got[1] / got[2]
        out.append(pair)
    return out


def pipeline_cost(threads: int = 0, steps: int = 2) -> dict:
    """``sphtest run`` of the 3D tube IC for ``steps`` base steps: whole wall time against the engine's."""
    from sphtest.problems import common
    scene = scenes.sod_tube_3d(64)
    with tempfile.TemporaryDirectory(prefix="sphtest-bench-") as tmp:
        prefix = Path(tmp) / "tube"
        common.write_ic(prefix, scene.ic)
        env = et.child_env()
        cmd = [sys.executable, "-m", "sphtest.cli", "run", "tube.par", "--set", f"nSteps={steps}",
               "--set", f"iOutInterval={steps}", "--threads", str(threads), "--quiet"]
        load_before = et.load_average()
        start = time.perf_counter()
        proc = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True, env=env)
        wall = time.perf_counter() - start
        if proc.returncode != 0:
            return {"error": (proc.stderr.strip().splitlines() or [f"exit {proc.returncode}"])[-1]}
        records = [json.loads(line) for line in (Path(tmp) / "tube.steps.jsonl").read_text().splitlines()]
    step_wall = sum(r["wall_seconds"] for r in records)
    updates = sum(r["particle_updates"] for r in records)
    return {"scene": scene.name, "n": scene.n, "threads": threads or os.cpu_count(), "steps": steps,
            "command_seconds": wall, "engine_step_seconds": step_wall, "overhead_seconds": wall - step_wall,
            "us_per_update_whole": 1e6 * wall / updates, "us_per_update_engine": 1e6 * step_wall / updates,
            "load_before": load_before, "load_after": et.load_average()}


def wait_policy_text() -> str:
    """The OpenMP wait settings the engine's processes get: the user's, else sphtest's own."""
    from sphtest.engine import threads
    given = {v: os.environ[v] for v in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT") if os.environ.get(v)}
    return " ".join(f"{k}={v}" for k, v in (given or threads.WAIT_POLICY).items()) + ("" if given else " (sphtest's)")


def _median(row, key):
    return row[key]["median"] if row and "error" not in row else None


def find(rows, kind_name_prefix: str, threads: int, busy_core: bool = False):
    """The row of a scene and thread count (``busy_core``: of the contention round)."""
    for r in rows:
        if ("error" not in r and r["scene"].startswith(kind_name_prefix) and r["threads"] == threads
                and bool(r.get("busy_core")) == busy_core):
            return r
    return None


def round_ratios(alternated, prefix: str, threads_a: int, threads_b: int, busy_core: bool = False) -> list:
    """us/update of threads_a over threads_b within each alternated round of a scene."""
    a, b = find(alternated, prefix, threads_a, busy_core), find(alternated, prefix, threads_b, busy_core)
    return [x / y for x, y in zip(a["per_round"], b["per_round"])] if a and b else []


def evaluate_goals(rows, peers=None, alternated=(), process_pairs=(), memory=None, code_table=None) -> list:
    """The issue's goals beside what was measured: {goal, target, measured, met}.

    ``alternated``: rows of ``measure_alternated``; where given, the ratio goals
    (2-thread speed-up, O(N)) are taken within its rounds. ``process_pairs``: rows of
    ``tube_process_pairs``, whose ratios the speed-up's reference also gives. ``memory``:
    ``blast_memory``'s result (None: not measured, ``--quick``). ``code_table``: the peer
    table (``code_peers``; None: no SWIFT goal).
    """
    out = [tube_goal(rows), speedup_goal(rows, alternated, process_pairs)]
    busy = busy_core_goal(alternated)
    if busy:
        out.append(busy)
    out += [pysph_goal(peers), sod1d_goal(rows), flatness_goal(rows, alternated)]
    if code_table is not None:
        out.append(swift_goal(code_table))
    if memory is not None:
        out.append(memory_goal(memory))
    return out


def _goal(goal: str, key: str, measured, reference: str, at_most: bool = True, shown=None) -> dict:
    """One row: met when ``measured`` is within GOALS[key] (at most, or at least)."""
    target = GOALS[key]
    met = None if measured is None else (measured <= target if at_most else measured >= target)
    return {"goal": goal, "target": f"{'<=' if at_most else '>='} {shown or target}", "measured": measured,
            "met": met, "reference": reference}


def tube_goal(rows) -> dict:
    us1 = _median(find(rows, "sod3d-", 1), "us_per_update")
    return _goal("3D Sod tube (18432, nSmooth 48), us/update, 1 thread", "sod3d_us_1thread", us1,
                 f"SWIFT {REFERENCE['SWIFT']['sod3d_us_1thread']}; the loops alone "
                 f"{REFERENCE['loops']['sod3d_us_1thread']}")


def speedup_goal(rows, alternated, process_pairs) -> dict:
    """The ratio within each round of the alternated windows (the host's drift cancels);
    the separate processes' ratio only where there was no alternated run."""
    us1 = _median(find(rows, "sod3d-", 1), "us_per_update")
    us2 = _median(find(rows, "sod3d-", 2), "us_per_update")
    separate = us1 / us2 if us1 and us2 else None
    paired = round_ratios(alternated, "sod3d-", 1, 2)
    speed = statistics.median(paired) if paired else separate
    how = (f"median of {len(paired)} alternated rounds {', '.join(f'{x:.2f}' for x in paired)}; separate processes "
           f"{_g(separate)}" if paired else "separate processes")
    tube = find(alternated, "sod3d-", 2)
    imbalance = [x for x in (tube or {}).get("core_imbalance_per_round", []) if x]
    if paired and imbalance:
        how += (f"; the slower core's time over the faster's before each round (`core_speeds`): median "
                f"{statistics.median(imbalance):.2f}, max {max(imbalance):.2f}")
    pair_ratios = [p["ratio"] for p in process_pairs if "ratio" in p]
    if pair_ratios:
        how += (f"; {len(pair_ratios)} pairs of processes back to back: median {statistics.median(pair_ratios):.2f} "
                f"({', '.join(f'{x:.2f}' for x in pair_ratios)})")
    swift = REFERENCE["SWIFT"]
    return _goal("3D Sod tube, 2-thread speed-up", "sod3d_speedup_2threads", speed,
                 f"{how}; SWIFT {swift['sod3d_us_1thread'] / swift['sod3d_us_2threads']:.2f}"
                 f" ({swift['sod3d_us_2threads']} us on 2 threads)", at_most=False)


def busy_core_goal(alternated) -> dict | None:
    busy = round_ratios(alternated, "sod3d-", 1, 2, busy_core=True)
    if not busy:
        return None
    row = find(alternated, "sod3d-", 2, busy_core=True)
    return _goal("3D Sod tube, 2-thread speed-up beside a busy core (a loop pinned to one core)",
                 "sod3d_speedup_busy_core", statistics.median(busy),
                 f"median of {len(busy)} alternated rounds {', '.join(f'{x:.2f}' for x in busy)}; "
                 f"load average {row['load_before'][0]:.1f} before; OpenMP wait: "
                 f"{row.get('wait_policy') or 'sphtest default'}", at_most=False)


def pysph_goal(peers) -> dict:
    ratio = None
    if peers:
        tube = next((p for p in peers.get("scenes", []) if p.get("scene_kind") == "sod3d" and "ratio" in p), None)
        ratio = tube["ratio"] if tube else None
    return _goal("3D Sod tube, PySPH us/particle-step over sphtest us/update (same IC, same run, 1 thread)",
                 "sod3d_vs_pysph", ratio,
                 f"PySPH 1.0b2 published {REFERENCE['PySPH 1.0b2']['sod3d_us_per_particle_step']} us", at_most=False)


def sod1d_goal(rows) -> dict:
    row = find(rows, "sod1d-", 1)
    windows = row["us_per_update"].get("values", []) if row else []
    how = f"median of {len(windows)} windows in one process ({min(windows):.3g}-{max(windows):.3g}); " if windows else ""
    return _goal("1D Sod (800 + 100), us/update, 1 thread", "sod1d_us", _median(row, "us_per_update"),
                 f"{how}SWIFT {REFERENCE['SWIFT']['sod1d_us']}; "
                 f"PySPH {REFERENCE['PySPH 1.0b2']['sod1d_us_per_particle_step']} (720)")


def flatness_goal(rows, alternated) -> dict:
    """(max/min - 1) of the lattices' cost per update over their sizes, within each alternated round."""
    costs = {}
    for side in (16, 32, 64):
        r = find(rows, f"lattice-{side}^3-ns32", 1)
        if r:
            costs[side] = _median(r, "us_per_update")
    separate = max(costs.values()) / min(costs.values()) - 1.0 if 16 in costs and len(costs) > 1 else None
    lattices = [r for r in alternated if "error" not in r and r["scene"].startswith("lattice-") and r["threads"] == 1]
    rounds = list(zip(*[r["per_round"] for r in lattices])) if len(lattices) > 1 else []
    flats = [max(v) / min(v) - 1.0 for v in rounds]
    flat = statistics.median(flats) if flats else separate
    has_64 = 64 in costs or any(r["n"] == 64 ** 3 for r in lattices)
    span = "16^3 to 64^3" if has_64 else "16^3 to 32^3 only (--quick)"
    # 16^3 (4096 particles) runs from cache: the larger pair alone shows the scaling itself.
    large = (f"; 32^3 to 64^3: {costs[64] / costs[32] - 1.0:+.0%}" if 32 in costs and 64 in costs else "")
    medians = ", ".join(f"{r['us_per_update']['median']:.2f}" for r in lattices)
    how = (f"median of {len(flats)} alternated rounds {', '.join(f'{x:.0%}' for x in flats)} "
           f"(medians {medians} us); separate processes {_g(separate, '{:.0%}')}: " if flats else "separate processes: ")
    return _goal(f"O(N): lattice nSmooth 32, 1 thread, us/update {span}: (max/min - 1)", "on_flatness", flat,
                 how + ", ".join(f"{k}^3: {v:.2f} us" for k, v in costs.items()) + large,
                 shown=f"{GOALS['on_flatness']:.0%}")


def memory_goal(memory: dict) -> dict:
    return _goal("thesis's 128^3 blast: the engine's bytes per particle", "blast128_bytes",
                 memory.get("engine_bytes_per_particle"),
                 f"RSS after {memory.get('steps')} steps less before the engine, "
                 f"peak {memory.get('peak_rss_bytes', 0) / 2**30:.2f} GiB (`sedov_thesis.py`)")


def code_peers(path: Path = HERE / "results" / "code_peers.json") -> dict | None:
    """The peer table's run (`code_peers.py`), if there is one."""
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def swift_goal(table: dict | None) -> dict:
    """sphtest's CPU us/update on the 3D tube over the fastest SWIFT scheme's, from the peer table."""
    # The 3D tube of `code_peers.py` (its scene "sod-3d-ci").
    rows = [r for r in (table or {}).get("rows", [])
            if str(r.get("scene", "")).startswith("sod-3d") and r.get("cpu_us_per_update")]
    ours = next((r for r in rows if r["code"] == "sphtest"), None)
    swift = sorted((r for r in rows if r["code"].startswith("swift")), key=lambda r: r["cpu_us_per_update"])
    goal = "3D Sod tube, sphtest's CPU us/update over SWIFT's (same IC, t = 0.6, 1 thread)"
    if not (ours and swift):
        return _goal(goal, "sod3d_vs_swift", None, "no `results/code_peers.json`: run `code_peers.py`")
    date = (table.get("meta") or {}).get("date", "")
    return _goal(goal, "sod3d_vs_swift", ours["cpu_us_per_update"] / swift[0]["cpu_us_per_update"],
                 f"`code_peers.py` {date}: sphtest {ours['cpu_us_per_update']:.2f} us, "
                 + ", ".join(f"{r['code']} {r['cpu_us_per_update']:.2f}" for r in swift))


def blast_memory(steps: int = 2, timeout: float = 1800) -> dict:
    """``sedov_thesis.py`` for a few steps in its own process: the engine's bytes per particle."""
    proc = subprocess.run([sys.executable, str(HERE / "sedov_thesis.py"), "--steps", str(steps), "--json", "-"],
                          capture_output=True, text=True, timeout=timeout, env=et.child_env())
    if proc.returncode != 0:
        return {"error": proc.stderr.strip().splitlines()[-1:] or ["failed"]}
    out = json.loads(proc.stdout)
    return {k: out.get(k) for k in ("engine_bytes_per_particle", "peak_rss_bytes", "steps", "n")}


# -- Markdown -----------------------------------------------------------------------------------

def _g(x, fmt="{:.3g}"):
    return "—" if x is None else fmt.format(x)


def markdown(result: dict) -> str:
    m = result["machine"]
    builds = sorted({r.get("engine_build") or "?" for r in result["engine"] if "error" not in r}) or [str(m.get("engine_build"))]
    lines = [f"# sphtest benchmarks ({'quick' if result['quick'] else 'full'})", "",
             f"- commit `{m['git']}`, {m['date']}",
             f"- CPU {m['cpu']}, {m['cores']} cores; Python {m['python']}, numpy {m['numpy']}",
             f"- engine build(s) measured: {', '.join(builds)}"
             + (" — **the engine was rebuilt during the run: cases are not comparable**" if len(builds) > 1 else ""),
             f"- load average at start {m['load_average']}, at end {result['load_end']}",
             f"- {result['repeats']} timed windows a case (the 1D tube 15 in a full run) after 1 warm-up step; median "
             "(spread = (max - min)/median)",
             "", "## Goals", "", "| goal | target | measured | met | reference |", "|---|---|---|---|---|"]
    for g in result["goals"]:
        met = "—" if g["met"] is None else ("yes" if g["met"] else "**no**")
        meas = _g(g["measured"], "{:.0%}" if "O(N)" in g["goal"] and g["measured"] is not None else "{:.3g}")
        lines.append(f"| {g['goal']} | {g['target']} | {meas} | {met} | {g['reference']} |")
    lines += ["", "## Engine cases", "",
              "| scene | N | nSmooth | thr | s/step | us/update | spread | CPU us/update | interactions/update "
              "| M interactions/s | k updates/s | substeps/window | peak RSS MB | engine B/particle | load (1 min) | build |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in result["engine"]:
        if "error" in r:
            lines.append(f"| {r['scene']} | | | {r['threads']} | error: {r['error']} |" + " |" * 11)
            continue
        lines.append(
            f"| {r['scene']} | {r['n']} | {r['n_smooth']:g} | {r['threads']} | {r['seconds_per_step']['median']:.3g} "
            f"| {r['us_per_update']['median']:.3g} | {r['us_per_update']['spread']:.0%} "
            f"| {r['cpu_us_per_update']['median']:.3g} | {r['interactions_per_update']['median']:.1f} "
            f"| {r['interactions_per_s']['median'] / 1e6:.3g} | {r['updates_per_s']['median'] / 1e3:.4g} "
            f"| {r['substeps']['median']:g} | {r['peak_rss_bytes'] / 2**20:.0f} | {r['engine_bytes_per_particle']:.0f} "
            f"| {r['load_before'][0]:.1f} | {(r.get('engine_build') or '?')[:6]} |")
    alt = result.get("alternated") or []
    if alt:
        lines += ["", "## Alternated in one process (the ratio goals)", "",
                  "Each round times one window of every case of a group back to back, so the host's drift "
                  "between cases cancels; the goals take their ratios within each round. Rows marked "
                  "(busy core) ran beside a Python busy loop pinned to one core.", "",
                  "| scene | thr | us/update per round | median | spread | phases, us/update over all rounds |",
                  "|---|---|---|---|---|---|"]
        for r in alt:
            if "error" in r:
                lines.append(f"| {r['scene']} | {r['threads']} | error: {r['error']} | | | |")
                continue
            phases = " ".join(f"{k} {v:.3g}" for k, v in r.get("phase_us_per_update", {}).items())
            lines.append(f"| {r['scene']}{' (busy core)' if r.get('busy_core') else ''} | {r['threads']} | {' '.join(f'{x:.3g}' for x in r['per_round'])} "
                         f"| {r['us_per_update']['median']:.3g} | {r['us_per_update']['spread']:.0%} | {phases} |")
    p = result.get("pipeline")
    if p:
        lines += ["", "## Whole pipeline (`sphtest run`, 3D tube)", ""]
        if "error" in p:
            lines.append(f"error: {p['error']}")
        else:
            lines.append(f"{p['steps']} base steps, {p['threads']} threads: command {p['command_seconds']:.2f} s, "
                         f"engine steps {p['engine_step_seconds']:.2f} s (overhead {p['overhead_seconds']:.2f} s: "
                         f"start-up, IC read, first density, snapshot); {p['us_per_update_whole']:.3g} us/update whole, "
                         f"{p['us_per_update_engine']:.3g} in the engine; load {p['load_before'][0]:.1f}")
    peers = result.get("peers")
    if peers is not None:
        import peers as peers_mod
        lines += ["", "## Peers (same IC, same run)", "", peers_mod.markdown(peers)]
    lines.append("")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="no 64^3 cases, one base step a window")
    ap.add_argument("--peers", action="store_true", help="also run PySPH on the 1D and 3D Sod ICs")
    ap.add_argument("--pysph-python", default=None,
                    help="the PySPH venv's python for --peers (default: $SPHTEST_PYSPH_PYTHON)")
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--no-pipeline", action="store_true", help="skip the `sphtest run` whole-pipeline case")
    ap.add_argument("--out", default=str(HERE / "results" / "latest"), help="PREFIX for PREFIX.json and PREFIX.md")
    args = ap.parse_args(argv)

    from sphtest.io import atomic
    machine = et.machine_info()
    print(f"sphtest benchmarks: commit {machine['git']}, {machine['cpu']}, {machine['cores']} cores, "
          f"load {machine['load_average']}", file=sys.stderr)
    rows = []
    for group, kind, size, ns, t, steps, windows in plan(args.quick, args.threads, args.repeats):
        row = et.measure_in_subprocess(kind, size, ns, t, steps=steps, repeats=windows)
        row["group"] = group
        rows.append(row)
        print(et.fmt_row(row), file=sys.stderr, flush=True)
    alternated = []
    for specs, steps, rounds in alternated_plan(args.quick, args.threads):
        got = et.alternated_in_subprocess(specs, steps=steps, rounds=rounds)
        alternated += got
        print("alternated: " + "; ".join(
            f"{r['scene']} {r['threads']}t " + ("error " + r["error"] if "error" in r else
                                               " ".join(f"{x:.2f}" for x in r["per_round"])) for r in got),
              file=sys.stderr, flush=True)
    for specs, steps, rounds in contention_plan(args.quick, args.threads):
        with et.busy_core() as loop:
            got = et.alternated_in_subprocess(specs, steps=steps, rounds=rounds)
        for r in got:
            r.update(busy_core=loop is not None, wait_policy=wait_policy_text())
        alternated += got if loop is not None else []
        print("alternated beside a busy core: " + "; ".join(
            f"{r['scene']} {r['threads']}t " + ("error " + r["error"] if "error" in r else
                                               " ".join(f"{x:.2f}" for x in r["per_round"])) for r in got),
              file=sys.stderr, flush=True)
    process_pairs = []
    if 1 in args.threads and 2 in args.threads:
        process_pairs = tube_process_pairs(3 if args.quick else 7, steps=2 if args.quick else 4,
                                           repeats=1 if args.quick else 3)
        print("process pairs: " + "; ".join(f"{_g(p['us_1thread'])} / {_g(p['us_2threads'])}" for p in process_pairs),
              file=sys.stderr, flush=True)
    result = {"machine": machine, "quick": args.quick, "repeats": args.repeats, "engine": rows,
              "alternated": alternated, "process_pairs": process_pairs, "goals_targets": GOALS,
              "reference": REFERENCE}
    if not args.no_pipeline:
        result["pipeline"] = pipeline_cost(threads=max(args.threads), steps=1 if args.quick else 2)
        print(f"pipeline: {result['pipeline']}", file=sys.stderr)
    peers = None
    if args.peers:
        import peers as peers_mod
        peers = peers_mod.run(quick=args.quick, python=args.pysph_python)
        result["peers"] = peers
    if not args.quick:
        result["memory"] = blast_memory()
        print(f"memory: {result['memory']}", file=sys.stderr)
    result["goals"] = evaluate_goals(rows, peers, alternated, process_pairs, result.get("memory"),
                                     code_peers() or {})
    result["load_end"] = et.load_average()
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic.write_text(out.with_suffix(".json"), json.dumps(result, indent=1, default=str) + "\n")
    text = markdown(result)
    atomic.write_text(out.with_suffix(".md"), text)
    print(text)
    print(f"wrote {out.with_suffix('.json')} and {out.with_suffix('.md')}", file=sys.stderr)


if __name__ == "__main__":
    main()
