"""How many OpenMP threads the engine takes, and how they wait.

Three decisions, each measured (benchmarks/README.md, "Threads on a shared machine"):

- **How idle threads wait.** libgomp's default keeps a thread that reaches a
  barrier polling 300000 times (7.5 ms on the EPYC measured) before it sleeps. The
  engine waits ~130 times a step of the 3D tube; where other processes want
  the cores, the poller takes the time slices the thread it waits for needs: 2
  threads ran the tube 4-5x slower than 1. Sleeping at once (passive) makes each
  barrier wait for a wake-up instead. ``WAIT_POLICY`` (3000 polls) was the best or
  near it of the settings measured in both a loaded and a busy-core setting. It is
  set for libgomp when the user has set neither of its variables, and read once,
  when libgomp loads. Other OpenMP runtimes keep their own defaults.
- **How many threads a small scene gets.** Beside other load, 2 threads ran 3D
  tubes of 4500 and 7776 particles and 1D tubes of 900 to 14400 slower than 1 (the
  18432-particle tube faster): below ``MIN_PARTICLES_PER_THREAD`` particles a thread,
  a step's barriers cost more than the work they share.
- **Jobs x threads within the cores** for sweeps and suites (``fit_jobs``).
- **Where the threads run** is the engine's own (``EngineConfig.pin_threads``,
  ``cpp/thread_placement.hpp``): taking every core, it holds each thread on a core
  of its own for a step. Beside another process's busy core the kernel kept both
  threads on the free one, and 2 threads ran slower than 1.
"""
from __future__ import annotations

import contextlib
import os

# Set for libgomp's load when neither is set by the user (see the module docstring):
# 3000 polls (~75 us on the EPYC of benchmarks/README.md) before a waiting thread sleeps.
WAIT_POLICY = {"GOMP_SPINCOUNT": "3000"}
_WAIT_VARIABLES = ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT")

# Fewer particles than this per thread and another thread costs more than it saves.
MIN_PARTICLES_PER_THREAD = 8000


@contextlib.contextmanager
def wait_policy():
    """``WAIT_POLICY`` in the environment while the engine's extension (and libgomp) loads.

    Taken back after, so that codes sphtest starts (``run --engine``, the peers)
    get the environment the user gave; sphtest's own child processes set it again.
    A user who sets OMP_WAIT_POLICY or GOMP_SPINCOUNT keeps theirs.
    """
    if any(os.environ.get(v) for v in _WAIT_VARIABLES):
        yield
        return
    os.environ.update(WAIT_POLICY)
    try:
        yield
    finally:
        for var in WAIT_POLICY:
            os.environ.pop(var, None)


def available_cores() -> int:
    """Cores this process may run on (its affinity mask, as libgomp counts them)."""
    try:
        return len(os.sched_getaffinity(0)) or 1
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def thread_ceiling() -> int:
    """The most threads the engine takes by itself: OMP_NUM_THREADS if set, else the cores."""
    env = os.environ.get("OMP_NUM_THREADS", "").split(",")[0].strip()
    if env.isdigit() and int(env) > 0:
        return int(env)
    return available_cores()


def engine_threads(requested: int, n_particles: int) -> int:
    """Threads for an engine of ``n_particles``: ``requested`` if > 0, else one per
    ``MIN_PARTICLES_PER_THREAD`` particles, at least 1, at most ``thread_ceiling()``."""
    if requested and requested > 0:
        return int(requested)
    return max(1, min(thread_ceiling(), n_particles // MIN_PARTICLES_PER_THREAD))


def fit_jobs(jobs: int | None, threads: int | None, *, jobs_given: bool = False, threads_given: bool = False,
             widest: int = 0, cores: int | None = None) -> tuple[int, int]:
    """Jobs at once and engine threads per job whose product stays within the cores.

    ``jobs``/``threads`` are the values asked for (None: not asked; threads 0: all
    cores); ``*_given`` says the user gave it on the command line, which is then
    kept. ``widest``: the most threads one job asks for by itself (a case's or a
    point's own ``threads``; 0: none does). What was not given is cut to fit:
    threads to cores // jobs, then jobs to cores // (threads of the widest job).
    Only a user who gives both (or more jobs than cores) gets more threads than cores.
    """
    cores = cores or available_cores()
    jobs = max(1, int(jobs or 1))
    if not threads and not threads_given:
        threads = max(1, cores // jobs)
    threads = int(threads or 0)
    if jobs * (threads or cores) > cores and not threads_given:
        threads = max(1, cores // jobs)
    want = max(threads or cores, widest)
    if jobs * want > cores and not jobs_given:
        jobs = max(1, cores // want)
    return jobs, threads
