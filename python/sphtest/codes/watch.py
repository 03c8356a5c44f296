"""Run another code's process under a wall-clock budget and a no-progress watch.

The code runs in its own process group (so a stop reaches every process it
started) and dies with sphtest (Linux). Progress is any change in the run
folder's files (a log line, a snapshot, a timing row) or the code's stdout and
stderr; when nothing changes for ``stall_seconds``, or the run outlives
``budget_seconds``, the group gets SIGTERM, then SIGKILL, and the run is a
``hang`` with the code's last lines. A non-zero exit is a ``crash``.
"""
from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

POLL_SECONDS = 0.5
TERM_GRACE_SECONDS = 5.0
LAST_LINES = 20


@dataclass
class Outcome:
    """How a watched process ended."""

    status: str                 # "ok", "crash" or "hang"
    exit_code: int | None       # None when stopped by sphtest
    wall_seconds: float
    cpu_seconds: float
    reason: str = ""
    last_lines: list = field(default_factory=list)


def _prctl():
    try:
        return ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):  # not Linux
        return None


PRCTL = _prctl()
_PR_SET_PDEATHSIG = 1


def die_with_parent():  # runs in a child between fork and exec
    if PRCTL is not None:
        PRCTL(_PR_SET_PDEATHSIG, signal.SIGKILL)


def _child_setup():  # between fork and exec: own group, killed with its parent
    os.setsid()
    die_with_parent()


def _signature(folder: Path, extra: list[Path]) -> tuple:
    """Sizes and modification times of the folder's files (not recursive) and ``extra``."""
    entries = []
    with contextlib.suppress(OSError):
        for entry in os.scandir(folder):
            with contextlib.suppress(OSError):
                if entry.is_file(follow_symlinks=False):
                    st = entry.stat(follow_symlinks=False)
                    entries.append((entry.name, st.st_size, st.st_mtime_ns))
    for path in extra:
        with contextlib.suppress(OSError):
            st = path.stat()
            entries.append((str(path), st.st_size, st.st_mtime_ns))
    return tuple(sorted(entries))


def last_lines(paths, count: int = LAST_LINES) -> list[str]:
    """The last non-empty lines of the first of ``paths`` that has any (a log, then stdout, ...)."""
    for path in paths:
        try:
            with open(path, "rb") as fh:
                fh.seek(0, os.SEEK_END)
                size = fh.tell()
                fh.seek(max(0, size - 16384))
                text = fh.read().decode(errors="replace")
        except OSError:
            continue
        lines = [ln.rstrip() for ln in text.splitlines() if ln.strip()]
        if lines:
            return lines[-count:]
    return []


def _stop(proc: subprocess.Popen):
    """SIGTERM to the group, SIGKILL after a grace period; returns the reaped child's (status, rusage)."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, sig)
        deadline = time.monotonic() + (TERM_GRACE_SECONDS if sig == signal.SIGTERM else 60.0)
        while time.monotonic() < deadline:
            pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                return status, usage
            time.sleep(0.1)
    _, status, usage = os.wait4(proc.pid, 0)
    return status, usage


def run(argv: list, cwd: Path, env: dict, stdout: Path, stderr: Path, *, budget_seconds: float | None = None,
        stall_seconds: float | None = None, watch: list[Path] = (), logs: list[Path] = (),
        started=None) -> Outcome:
    """Run ``argv`` in ``cwd`` and watch it; ``logs`` are read for the last lines (then stdout, stderr).

    ``started(proc)`` is called once the process runs (for progress messages).
    """
    cwd = Path(cwd)
    start = time.monotonic()
    with open(stdout, "wb") as out, open(stderr, "wb") as err:
        try:
            proc = subprocess.Popen([str(a) for a in argv], cwd=cwd, env=env, stdout=out, stderr=err,
                                    stdin=subprocess.DEVNULL, preexec_fn=_child_setup)
        except OSError as exc:
            return Outcome("crash", 127, 0.0, 0.0, f"cannot start {argv[0]}: {exc.strerror or exc}")
        if started is not None:
            started(proc)
        extra = [Path(stdout), Path(stderr), *map(Path, watch)]
        seen = _signature(cwd, extra)
        last_change = start
        reason = ""
        usage = None
        status_word = None
        try:
            while True:
                pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
                if pid:
                    proc.returncode = os.waitstatus_to_exitcode(status)
                    break
                now = time.monotonic()
                current = _signature(cwd, extra)
                if current != seen:
                    seen, last_change = current, now
                if budget_seconds and now - start > budget_seconds:
                    reason = f"still running after its wall-clock budget of {budget_seconds:.0f} s"
                elif stall_seconds and now - last_change > stall_seconds:
                    reason = f"no new output, log line or snapshot for {stall_seconds:.0f} s"
                if reason:
                    status_word = "hang"
                    status, usage = _stop(proc)
                    proc.returncode = os.waitstatus_to_exitcode(status)
                    break
                time.sleep(POLL_SECONDS)
        except BaseException:
            if proc.returncode is None:
                _stop(proc)
            raise
    wall = time.monotonic() - start
    cpu = (usage.ru_utime + usage.ru_stime) if usage is not None else 0.0
    tail = last_lines([*map(Path, logs), Path(stdout), Path(stderr)])
    if status_word == "hang":
        return Outcome("hang", None, wall, cpu, reason, tail)
    code = proc.returncode
    if code != 0:
        why = f"killed by signal {-code}" if code < 0 else f"exit code {code}"
        err_tail = last_lines([Path(stderr)])
        return Outcome("crash", code, wall, cpu, why, err_tail or tail)
    return Outcome("ok", 0, wall, cpu, "", tail)
