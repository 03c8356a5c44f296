"""OpenMP wait policies on a quiet core pair and beside one busy core: 1 against 2 threads.

libgomp reads its wait policy (``OMP_WAIT_POLICY``, ``GOMP_SPINCOUNT``) once, when
it loads, so each policy runs in its own child process. A child loads one
``sphtest ic`` scene, makes an engine per thread count, and times their windows in
turn (1, 2, 2, 1, ...): its speed-up is taken within the child. The parent runs the
children round after round, the policies' order reversed every other round, and
in each round once quiet and once beside a busy loop pinned to one core (the
contention a CI runner, a second sweep job or a build makes). The CPU time the
rest of the machine used meanwhile (other users' load) is measured from
``/proc/stat`` beside every child.

    PYTHONPATH=python python benchmarks/thread_policy.py --rounds 7 --json results/thread_policy.json
    PYTHONPATH=python python benchmarks/thread_policy.py --ic 'sod --preset ci' --steps 20 --policies default passive

Policies: ``default`` (libgomp's own: spin ~300000 polls, then sleep), ``passive``
(``OMP_WAIT_POLICY=passive``: sleep at once), ``active`` (spin ~forever) and
``spin:N`` (``GOMP_SPINCOUNT=N``). ``sphtest`` is the environment sphtest sets
itself when the user sets neither (``sphtest.engine.threads``).
"""
from __future__ import annotations

import argparse
import contextlib
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import engine_throughput as et  # noqa: E402  (its scenes import finds sphtest: installed, else this checkout)

POLICY_VARS = ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT")


def policy_env(name: str) -> dict:
    """The OpenMP variables of a policy name (None: unset)."""
    if name == "default":
        # libgomp's own when both are unset (env.c: 300000 polls, ~3 ms); set
        # explicitly, so that sphtest's own setting (for unset variables) stays out.
        return {"OMP_WAIT_POLICY": None, "GOMP_SPINCOUNT": "300000"}
    if name == "sphtest":
        return {}  # whatever sphtest itself sets when both are unset
    if name in ("passive", "active"):
        return {"OMP_WAIT_POLICY": name, "GOMP_SPINCOUNT": None}
    if name.startswith("spin:") and name[5:].isdigit():
        return {"OMP_WAIT_POLICY": None, "GOMP_SPINCOUNT": name[5:]}
    raise SystemExit(f"--policies {name!r}: expected default, sphtest, passive, active or spin:N")


def child_env(name: str) -> dict:
    env = dict(os.environ)
    for var in POLICY_VARS:
        env.pop(var, None)
    for var, value in policy_env(name).items():
        if value is not None:
            env[var] = value
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT / "python"), env.get("PYTHONPATH")]))
    return env


# -- the machine's other load -------------------------------------------------------------

def cpu_jiffies() -> tuple:
    """(busy, total) jiffies of all cores from /proc/stat."""
    fields = [int(x) for x in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    idle = fields[3] + fields[4]  # idle + iowait
    total = sum(fields[:8])       # guest time is already in user
    return total - idle, total


def process_jiffies(pid: int) -> int:
    """utime + stime of one process (and its waited-for children)."""
    parts = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return sum(int(x) for x in parts[11:15])


def own_children_jiffies() -> float:
    """CPU seconds of this process's waited-for children, in jiffies."""
    import resource
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (ru.ru_utime + ru.ru_stime) * os.sysconf("SC_CLK_TCK")


# -- one child: engines of each thread count in turn --------------------------------------

def run_child(par: Path, threads: list, steps: int, windows: int, warmup: int) -> dict:
    from sphtest.engine import Engine, runner
    from sphtest.io import params as params_mod

    settings = runner.settings_from(params_mod.load(par, require_infile=True))
    _, pos, vel, mass, u = runner.load_initial_conditions(settings.infile, settings)
    engines = {}
    for t in threads:
        cfg = settings.engine.__class__(**{**settings.engine.__dict__, "threads": t})
        engines[t] = Engine(pos, vel, mass, u, cfg)
        for _ in range(warmup):
            engines[t].step(settings.delta)
    per = {t: [] for t in threads}
    cpu = {t: [] for t in threads}
    used = {t: set() for t in threads}
    for w in range(windows):
        order = threads if w % 2 == 0 else list(reversed(threads))
        for t in order:
            c0 = time.process_time()
            recs = [engines[t].step(settings.delta) for _ in range(steps)]
            updates = sum(r.particle_updates for r in recs)
            per[t].append(1e6 * sum(r.wall_seconds for r in recs) / updates)
            cpu[t].append(1e6 * (time.process_time() - c0) / updates)
            used[t].update(r.threads for r in recs)
    return {"n": len(mass), "us_per_update": per, "cpu_us_per_update": cpu,
            "threads_used": {t: sorted(v) for t, v in used.items()},
            "env": {v: os.environ.get(v) for v in POLICY_VARS}}


def child(par: Path, policy: str, threads, steps: int, windows: int, warmup: int, timeout: float,
          busy_pid: int | None = None) -> dict:
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", str(par), "--threads", *map(str, threads),
           "--steps", str(steps), "--windows", str(windows), "--warmup", str(warmup)]
    busy0, total0 = cpu_jiffies()
    kids0 = own_children_jiffies()
    busy_loop0 = process_jiffies(busy_pid) if busy_pid else 0
    start = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=child_env(policy), timeout=timeout,
                          cwd=par.parent)
    wall = time.perf_counter() - start
    busy1, total1 = cpu_jiffies()
    kids = own_children_jiffies() - kids0
    busy_loop = (process_jiffies(busy_pid) - busy_loop0) if busy_pid else 0
    if proc.returncode != 0:
        return {"policy": policy, "error": (proc.stderr.strip().splitlines() or ["exit %d" % proc.returncode])[-1]}
    out = json.loads(proc.stdout)
    cores = (os.cpu_count() or 1) / max(total1 - total0, 1)  # jiffies -> cores busy over the child
    out.update({"policy": policy, "wall_seconds": wall, "machine_busy_cores": (busy1 - busy0) * cores,
                "child_cores": kids * cores, "busy_loop_cores": busy_loop * cores,
                "other_cores": (busy1 - busy0 - kids - busy_loop) * cores, "loadavg": os.getloadavg()[0]})
    return out


# -- the parent ------------------------------------------------------------------------------

def speedup(row: dict, a: int, b: int) -> float:
    """Median a-thread window over median b-thread window, within one child."""
    per = row["us_per_update"]
    return statistics.median(per[str(a)]) / statistics.median(per[str(b)])


def summarise(rows, loads, policies, threads, others_below: float | None = None) -> dict:
    """Per load and policy: the median speed-up over the children (min, max), the
    median 1- and 2-thread us/update and the others' load; only the children during
    which the rest of the machine used fewer than ``others_below`` cores, if given."""
    title = "all children" if others_below is None else f"children with others' load < {others_below:g} cores"
    print(f"\n{title}: median speed-up (min-max), us/update, others' load in cores", file=sys.stderr)
    out = {}
    for load in loads:
        for name in policies:
            ok = [x for x in rows if x["load"] == load and x["policy"] == name and "error" not in x
                  and (others_below is None or x["other_cores"] < others_below)]
            if not ok:
                continue
            s = [speedup(x, threads[0], threads[-1]) for x in ok]
            one = [statistics.median(x["us_per_update"][str(threads[0])]) for x in ok]
            two = [statistics.median(x["us_per_update"][str(threads[-1])]) for x in ok]
            bg = [x["other_cores"] for x in ok]
            out[f"{load}/{name}"] = {"speedup": statistics.median(s), "min": min(s), "max": max(s),
                                     "us_1": statistics.median(one), "us_2": statistics.median(two),
                                     "others_cores": statistics.median(bg), "children": len(ok)}
            print(f"  {load:5} {name:12} {statistics.median(s):5.2f} ({min(s):.2f}-{max(s):.2f})  "
                  f"1t {statistics.median(one):.2f} us  2t {statistics.median(two):.2f} us  "
                  f"others {statistics.median(bg):.2f}  ({len(ok)} children)", file=sys.stderr)
    return out


def write_benchmark_scene(case: str, folder: Path) -> Path:
    """A benchmark scene's IC (``engine_throughput.parse_case``'s KIND:SIZE[:NSMOOTH]) as files."""
    from sphtest.problems import common
    scene = et.scenes.build(*et.parse_case(case))
    if scene.ic is None:
        raise SystemExit(f"--scene {case}: {scene.name} has no IC files; expected sod1d, sod3d or sedov3d")
    common.write_ic(folder / "scene", scene.ic)
    return folder / "scene.par"


def write_scene(ic_args: str, folder: Path) -> Path:
    """``sphtest ic IC_ARGS`` as a user writes it; returns the parameter file."""
    env = child_env("default")
    subprocess.run([sys.executable, "-m", "sphtest.cli", "ic", *ic_args.split(), "-o", "scene"],
                   cwd=folder, env=env, check=True, capture_output=True)
    return folder / "scene.par"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--child", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--par", type=Path, help="a parameter file to time (default: --preset's scene, written fresh)")
    ap.add_argument("--ic", default="sod --preset ci-3d", help="`sphtest ic` arguments of the scene when --par is not given")
    ap.add_argument("--scene", default=None, metavar="KIND:SIZE[:NSMOOTH]",
                    help="instead, a benchmark scene's IC (benchmarks/scenes.py: sod1d, sod3d, sedov3d)")
    ap.add_argument("--policies", nargs="+", default=["default", "passive", "spin:1000", "spin:10000"])
    ap.add_argument("--loads", nargs="+", default=["quiet", "busy"], choices=["quiet", "busy"],
                    help="busy: a Python busy loop pinned to the last core while the children run")
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--steps", type=int, default=3, help="base steps a window")
    ap.add_argument("--windows", type=int, default=4, help="windows of each thread count per child")
    ap.add_argument("--warmup", type=int, default=1)
    ap.add_argument("--timeout", type=float, default=900)
    ap.add_argument("--nice", type=int, default=0,
                    help="run the children and the busy loop at this niceness (e.g. -19 as root: on a machine "
                         "others load, a quiet machine's share of the cores for what is measured)")
    ap.add_argument("--others-below", type=float, default=0.3,
                    help="also summarise the children during which the rest of the machine used fewer cores")
    ap.add_argument("--json", dest="json_out", default=None, help="where to write every child's figures")
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(run_child(args.child, args.threads, args.steps, args.windows, args.warmup)))
        return 0
    for name in args.policies:
        policy_env(name)
    if args.nice:
        os.nice(args.nice)  # inherited by the children and the busy loop
        # With autogroups the kernel shares the cores between autogroups first: the
        # group's own weight is what gives its processes a quiet machine's share.
        with contextlib.suppress(OSError):
            Path("/proc/self/autogroup").write_text(str(args.nice))
    with tempfile.TemporaryDirectory(prefix="sphtest-threads-") as tmp:
        if args.par:
            par = args.par.resolve()
        elif args.scene:
            par = write_benchmark_scene(args.scene, Path(tmp))
        else:
            par = write_scene(args.ic, Path(tmp))
        rows = []
        for r in range(args.rounds):
            for load in (args.loads if r % 2 == 0 else list(reversed(args.loads))):
                with et.busy_core() if load == "busy" else contextlib.nullcontext() as busy:
                    for name in (args.policies if r % 2 == 0 else list(reversed(args.policies))):
                        row = child(par, name, args.threads, args.steps, args.windows, args.warmup, args.timeout,
                                    busy)
                        row.update({"round": r, "load": load})
                        rows.append(row)
                        if "error" in row:
                            print(f"round {r} {load:5} {name:12} ERROR {row['error']}", file=sys.stderr)
                            continue
                        med = {t: statistics.median(v) for t, v in row["us_per_update"].items()}
                        print(f"round {r} {load:5} {name:12} " + " ".join(f"{t}t {v:6.2f}" for t, v in med.items())
                              + f"  speed-up {speedup(row, args.threads[0], args.threads[-1]):5.2f}"
                              + f"  others {row['other_cores']:4.2f} cores  load {row['loadavg']:.1f}", file=sys.stderr, flush=True)
    summary = {"all": summarise(rows, args.loads, args.policies, args.threads)}
    if args.others_below is not None:
        summary[f"others < {args.others_below:g}"] = summarise(rows, args.loads, args.policies, args.threads,
                                                              args.others_below)
    if args.json_out:
        from sphtest.io import atomic
        text = json.dumps({"argv": sys.argv[1:], "cores": os.cpu_count(), "summary": summary, "children": rows},
                          indent=1) + "\n"
        atomic.write_text(args.json_out, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
