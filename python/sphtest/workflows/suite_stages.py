"""One stage of a case: a verb run as a measured subprocess, and the recipe cache of what it makes.

Each stage's stdout/stderr go to ``<logs>/<stage>.out|.err``; its wall seconds, CPU
seconds and peak memory come from ``os.wait4`` on that one child (exact even when
several cases run at once). Glasses and ICs are cached by their recipe.
"""
from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from .. import __version__
from ..codes.watch import PRCTL, die_with_parent
from ..io import cache as cache_mod
from ..io.atomic import link_or_copy, write_text


@dataclass
class StageResult:
    """What one stage cost and how it ended."""

    name: str
    argv: list
    returncode: int
    wall_seconds: float
    cpu_seconds: float
    max_rss_mb: float
    cached: bool = False
    error: str = ""

    @property
    def ok(self) -> bool:
        return self.returncode == 0


def _child_env(threads: int = 0) -> dict:
    """A stage's environment: this very sphtest first on PYTHONPATH (cwd changes), OpenMP held to ``threads``."""
    env = os.environ.copy()
    if threads:  # verbs without --threads (ic) would otherwise take every core
        env["OMP_NUM_THREADS"] = str(threads)
    package_root = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = os.pathsep.join([package_root] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    return env


def _last_line(path: Path) -> str:
    with contextlib.suppress(OSError):
        lines = [ln.strip() for ln in path.read_text(errors="replace").splitlines() if ln.strip()]
        if lines:
            return lines[-1][:400]
    return ""


def sphtest_argv(*args) -> list[str]:
    """The command line of one sphtest verb run by this Python."""
    return [sys.executable, "-m", "sphtest.cli", *map(str, args)]


def run_stage(name: str, argv: list, cwd: Path, log_dir: Path, timeout: float | None = None,
              threads: int = 0) -> StageResult:
    """Run ``argv`` in ``cwd`` with stdout/stderr in ``log_dir/<name>.out|.err``; measure it.

    Wall time is the elapsed time; CPU seconds (user + system) and peak resident
    memory are this child's own (``os.wait4``), including its waited-for children.
    The child is killed if this process dies (Linux), so a killed sweep leaves no
    orphan writing into a point folder.
    """
    log_dir.mkdir(parents=True, exist_ok=True)
    out_path, err_path = log_dir / f"{name}.out", log_dir / f"{name}.err"
    start = time.perf_counter()
    with open(out_path, "wb") as out, open(err_path, "wb") as err:
        try:
            proc = subprocess.Popen(argv, cwd=cwd, stdout=out, stderr=err, stdin=subprocess.DEVNULL,
                                    env=_child_env(threads), preexec_fn=die_with_parent if PRCTL else None)
        except OSError as exc:
            return StageResult(name, list(argv), 127, 0.0, 0.0, 0.0, error=f"{name}: cannot start: {exc}")
        timer = None
        if timeout:
            timer = threading.Timer(timeout, proc.kill)
            timer.start()
        try:
            _, status, usage = os.wait4(proc.pid, 0)
        finally:
            if timer:
                timer.cancel()
        proc.returncode = code = os.waitstatus_to_exitcode(status)
    wall = time.perf_counter() - start
    result = StageResult(name, list(argv), code, wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024.0)
    if code != 0:
        if code < 0 and timeout and wall >= timeout:
            result.error = f"{name}: killed after the {timeout:g} s timeout"
        else:
            result.error = f"{name}: exit {code}: {_last_line(err_path) or _last_line(out_path) or 'no message'}"
    return result


# ----------------------------------------------------------------------------- cache

def recipe_key(kind: str, recipe: dict) -> str:
    """A short stable hash of a recipe (and the sphtest version that makes it)."""
    text = json.dumps({"kind": kind, "recipe": recipe, "version": __version__}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def cached_build(cache: Path, kind: str, recipe: dict, files: list[str], build, case_dir: Path) -> tuple[bool, StageResult | None]:
    """Put ``files`` made by ``build(folder)`` into ``case_dir``, from the cache when the recipe is there.

    ``build(folder) -> StageResult`` writes the files into ``folder``; a failed build
    leaves nothing in the cache. Returns (was cached, the build's result or None).
    """
    entry = cache / kind / recipe_key(kind, recipe)
    with cache_mod.locked(entry.with_suffix(".lock")):
        hit = all((entry / f).is_file() for f in files)
        result = None
        if not hit:
            tmp = entry.with_name(entry.name + f".tmp{os.getpid()}-{threading.get_ident()}")
            shutil.rmtree(tmp, ignore_errors=True)
            tmp.mkdir(parents=True)
            result = build(tmp)
            for f in tmp.iterdir():  # the build's logs go with the case that ran it
                if f.suffix in (".out", ".err"):
                    shutil.copy2(f, case_dir / "logs" / f.name)
            if not result.ok or not all((tmp / f).is_file() for f in files):
                if result.ok:
                    result.returncode, result.error = 1, f"{result.name}: did not write {', '.join(files)}"
                shutil.rmtree(tmp, ignore_errors=True)
                return False, result
            write_text(tmp / "recipe.json", json.dumps({"kind": kind, "recipe": recipe, "version": __version__},
                                                        indent=1, default=str))
            shutil.rmtree(entry, ignore_errors=True)
            os.replace(tmp, entry)
        for f in files:
            link_or_copy(entry / f, case_dir / f)
        for extra in entry.iterdir():  # figures made with the files (relax writes PNGs)
            if extra.suffix == ".png" or extra.name.endswith("_history.csv"):
                link_or_copy(extra, case_dir / extra.name)
    return hit, result
