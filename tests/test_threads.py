"""The engine's thread use: the wait policy libgomp gets, the automatic thread count,
and jobs x threads within the cores for sweeps and suites."""
import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from conftest import sphtest_env

from sphtest.engine import Engine, EngineConfig, threads
from sphtest.workflows import suite, suite_cases, suite_chain, sweep


def _libgomp_settings(**env) -> str:
    """What libgomp reports at its load (OMP_DISPLAY_ENV) in a fresh Python importing the engine,
    and the OpenMP variables the process's environment holds after it."""
    clean = {k: v for k, v in sphtest_env().items() if k not in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT")}
    clean.update(env, OMP_DISPLAY_ENV="verbose")
    code = ("import os, sphtest.engine.core; "
            "print('AFTER', os.environ.get('OMP_WAIT_POLICY'), os.environ.get('GOMP_SPINCOUNT'))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=clean, timeout=120)
    assert proc.returncode == 0, proc.stderr
    if "GOMP_SPINCOUNT" not in proc.stderr:
        pytest.skip("the engine's OpenMP runtime is not libgomp (no GOMP_SPINCOUNT in OMP_DISPLAY_ENV)")
    return proc.stderr + proc.stdout


def _spincount(report: str) -> str:
    line = next(ln for ln in report.splitlines() if "GOMP_SPINCOUNT" in ln)
    return line.split("=", 1)[1].strip().strip("'")


def test_libgomp_gets_the_policy_and_the_environment_is_given_back():
    report = _libgomp_settings()
    # sphtest's policy: a short poll before sleeping; libgomp's own default polls 300000 times.
    assert _spincount(report) == threads.WAIT_POLICY["GOMP_SPINCOUNT"] != "300000"
    assert "AFTER None None" in report  # codes sphtest starts get the user's environment


def test_a_users_own_wait_setting_is_kept():
    assert _spincount(_libgomp_settings(GOMP_SPINCOUNT="1234")) == "1234"
    assert _spincount(_libgomp_settings(OMP_WAIT_POLICY="active")) not in ("0", "300000")


def test_engine_threads_from_the_particle_count(monkeypatch):
    monkeypatch.setenv("OMP_NUM_THREADS", "4")
    per = threads.MIN_PARTICLES_PER_THREAD
    assert threads.engine_threads(0, 225) == 1
    assert threads.engine_threads(0, 2 * per - 1) == 1
    assert threads.engine_threads(0, 2 * per) == 2
    assert threads.engine_threads(0, 100 * per) == 4      # OMP_NUM_THREADS is the ceiling
    assert threads.engine_threads(3, 10) == 3             # an explicit count wins
    monkeypatch.delenv("OMP_NUM_THREADS")
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1, 2}, raising=False)
    assert threads.engine_threads(0, 100 * per) == 3      # else the cores this process may use


def test_a_small_engine_steps_on_one_thread_by_itself(monkeypatch):
    monkeypatch.setenv("OMP_NUM_THREADS", "2")
    rng = np.random.default_rng(3)
    for n, expected in ((300, 1), (2 * threads.MIN_PARTICLES_PER_THREAD, 2)):
        pos = rng.uniform(-0.5, 0.5, (n, 3))
        eng = Engine(pos, None, np.full(n, 1.0 / n), 1.0, EngineConfig(n_smooth=32.0))
        assert eng.step(1e-4).threads == expected, n
        eng = Engine(pos, None, np.full(n, 1.0 / n), 1.0, EngineConfig(n_smooth=32.0, threads=2))
        assert eng.step(1e-4).threads == 2


@pytest.mark.parametrize("asked, given, widest, expected", [
    ((None, None), (False, False), 0, (1, 8)),    # one job with every core
    ((4, None), (False, False), 0, (4, 2)),       # cores shared by the jobs
    ((4, 4), (False, False), 0, (4, 2)),          # a suite file's 4 x 4: threads cut
    ((4, 4), (True, False), 0, (4, 2)),
    ((4, 4), (False, True), 0, (2, 4)),           # --threads 4 kept: jobs cut
    ((4, 4), (True, True), 0, (4, 4)),            # both given: the user's
    ((4, 0), (False, True), 0, (1, 0)),           # --threads 0 (all cores): one job
    ((4, 1), (False, False), 4, (2, 1)),          # a case of 4 threads: 2 jobs
    ((16, 1), (True, False), 0, (16, 1)),         # more jobs than cores when asked
])
def test_fit_jobs_keeps_jobs_times_threads_within_the_cores(asked, given, widest, expected):
    assert threads.fit_jobs(*asked, jobs_given=given[0], threads_given=given[1], widest=widest, cores=8) == expected


def _one_core(monkeypatch):
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0}, raising=False)


def test_suite_and_sweep_fit_their_jobs_to_the_cores(tmp_path, monkeypatch):
    path = tmp_path / "s.toml"
    path.write_text(textwrap.dedent("""
        [suite]
        jobs = 2
        threads = 2
        [[case]]
        name = "a"
        ic = { test = "sod", preset = "ci" }
        bounds = { L1_rho = 1.0 }
        [[case]]
        name = "b"
        ic = { test = "sod", preset = "ci" }
        threads = 3
        bounds = { L1_rho = 1.0 }
        """))
    s = suite_cases.load_suite(str(path))
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1, 2, 3}, raising=False)
    assert suite.jobs_and_threads(s, s.cases[:1]) == (2, 2)
    assert suite.jobs_and_threads(s, s.cases) == (1, 2)          # case b's 3 threads: one job at a time
    assert suite.jobs_and_threads(s, s.cases[:1], jobs=4) == (4, 1)
    assert suite.jobs_and_threads(s, s.cases[:1], jobs=4, threads=4) == (4, 4)
    sw = tmp_path / "w.toml"
    sw.write_text(textwrap.dedent("""
        [sweep]
        threads_per_job = 2
        [base]
        ic = { test = "sod", preset = "ladder-1d", resolution = 80 }
        [grid]
        nSmooth = [4, 5]
        """))
    w = sweep.load_sweep(sw)
    assert sweep.jobs_and_threads(w) == (2, 2)
    assert sweep.jobs_and_threads(w, jobs=4) == (4, 1)
    assert sweep.jobs_and_threads(w, threads_per_job=4) == (1, 4)
    _one_core(monkeypatch)
    assert sweep.jobs_and_threads(w) == (1, 1)


def test_a_suite_that_names_no_threads_lets_each_scene_pick_under_its_share(tmp_path):
    case = suite_cases.Case(name="a", ic={"test": "sod", "preset": "ci"})
    ceiling = suite_chain.ChainOptions(cache=str(tmp_path), threads=2, threads_ceiling=True)
    run = suite_chain.CaseRun(case, tmp_path / "a", ceiling)
    assert (run.threads, run.thread_arg) == (2, 0)   # OMP_NUM_THREADS 2, --threads 0: by the particle count
    exact = suite_chain.ChainOptions(cache=str(tmp_path), threads=2)
    assert suite_chain.CaseRun(case, tmp_path / "b", exact).thread_arg == 2
    own = suite_cases.Case(name="c", ic={"test": "sod", "preset": "ci"}, threads=1)
    assert suite_chain.CaseRun(own, tmp_path / "c", ceiling).thread_arg == 1


def test_a_suite_on_one_core_runs_one_job_on_one_thread(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(textwrap.dedent("""
        [suite]
        jobs = 2
        threads = 2
        [[case]]
        name = "sod"
        ic = { test = "sod", preset = "ci" }
        set = { nSteps = 2, iOutInterval = 2 }
        check = false
        compare = { plot = false }
        bounds = { L1_rho = 1.0 }
        """))
    core = min(os.sched_getaffinity(0))
    proc = subprocess.run([sys.executable, "-m", "sphtest.cli", "suite", str(path), "--quiet", "-o", "out"],
                          cwd=tmp_path, capture_output=True, text=True, env=sphtest_env(), timeout=300,
                          preexec_fn=lambda: os.sched_setaffinity(0, {core}))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert (summary["jobs"], summary["threads"]) == (1, 1)
    steps = [json.loads(line) for line in next((tmp_path / "out" / "sod").rglob("*.steps.jsonl")).open()]
    assert steps and {s["threads"] for s in steps} == {1}


_PLACEMENT = textwrap.dedent("""
    import json, os, sys
    import numpy as np
    from sphtest.engine import Engine, EngineConfig
    cores = os.sched_getaffinity(0)
    rng = np.random.default_rng(5)
    pos = rng.uniform(-0.5, 0.5, (4000, 3))
    out = {}
    for name, threads, pin in (("all", len(cores), True), ("unpinned", len(cores), False), ("one", 1, True)):
        # (keep_step_start: stop() is asked between substeps, where it looks at the placement)
        eng = Engine(pos, None, np.full(len(pos), 2.5e-4), 1.0, EngineConfig(n_smooth=32.0, threads=threads,
                                                                             pin_threads=pin, keep_step_start=True))
        during = []
        records = [eng.step(1e-3, stop=lambda: during.append(sorted(os.sched_getaffinity(0))) and False)
                   for _ in range(2)]
        out[name] = {"pinned": [r.pinned for r in records], "during": during,
                     "after": sorted(os.sched_getaffinity(0)), "pos": eng.get("pos").tolist()}
    out["cores"] = sorted(cores)
    print(json.dumps(out))
""")


_two_cores = pytest.mark.skipif(not hasattr(os, "sched_getaffinity") or len(os.sched_getaffinity(0)) < 2,
                                reason="core placement needs Linux and at least 2 cores")


def _placement(**env) -> dict:
    clean = {k: v for k, v in sphtest_env().items() if k not in ("OMP_PROC_BIND", "OMP_PLACES", "GOMP_CPU_AFFINITY")}
    clean.update(env)
    proc = subprocess.run([sys.executable, "-c", _PLACEMENT], capture_output=True, text=True, env=clean, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


@_two_cores
def test_an_engine_taking_every_core_holds_each_thread_on_its_own_for_a_step():
    out = _placement()
    cores = out["cores"]
    everything = out["all"]
    assert everything["pinned"] == [True, True]
    # Between substeps the calling thread is on one core of the process's; after, on all of them again.
    assert everything["during"] and all(len(d) == 1 and d[0] in cores for d in everything["during"])
    assert everything["after"] == cores
    for name in ("unpinned", "one"):  # asked not to, or one thread: the kernel places it
        assert out[name]["pinned"] == [False, False]
        assert all(d == cores for d in out[name]["during"]) and out[name]["after"] == cores
    # Where the threads run changes no bit.
    assert everything["pos"] == out["unpinned"]["pos"] == out["one"]["pos"]


@_two_cores
def test_a_users_own_thread_binding_is_left_alone():
    out = _placement(OMP_PROC_BIND="false")
    assert out["all"]["pinned"] == [False, False]
    assert all(d == out["cores"] for d in out["all"]["during"])
