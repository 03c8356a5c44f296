"""sphtest's one cache: relaxed glasses and built ICs, shared by every verb.

``sphtest ic``, ``suite``, ``sweep`` and the stability suite all read and fill the
same folder, so a glass is relaxed once whoever asks for it first:

- where: an explicit ``--cache DIR``, else ``$SPHTEST_CACHE``, else
  ``$XDG_CACHE_HOME/sphtest``, else ``~/.cache/sphtest``;
- what: ``glasses/glass-<key>.npz`` (``sphtest.glass.make.cached_glass``) and the
  suites' stage products ``ic/<key>/`` and ``relax/<key>/``
  (``sphtest.workflows.suite_stages.cached_build``), each keyed by a hash of its recipe;
- two processes at once: an entry is made under an exclusive lock beside it, and
  written to a temporary name then renamed, so the second waits and reads what the
  first wrote, and no reader sees half an entry.
"""
from __future__ import annotations

import contextlib
import os
from pathlib import Path

GLASSES = "glasses"


def root(explicit=None) -> Path:
    """The cache folder: ``explicit``, else ``$SPHTEST_CACHE``, else ``$XDG_CACHE_HOME/sphtest``,
    else ``~/.cache/sphtest`` (absolute, not created)."""
    if explicit is not None and str(explicit) != "":
        return Path(explicit).expanduser().resolve()
    env = os.environ.get("SPHTEST_CACHE")
    if env:
        return Path(env).expanduser().resolve()
    xdg = os.environ.get("XDG_CACHE_HOME")
    # The XDG specification: a relative path is invalid and is ignored.
    base = Path(xdg) if xdg and os.path.isabs(xdg) else Path.home() / ".cache"
    return (base / "sphtest").resolve()


def glasses(explicit=None) -> Path:
    """Where the relaxed glasses are: ``root(explicit)/glasses``."""
    return root(explicit) / GLASSES


@contextlib.contextmanager
def locked(path):
    """An exclusive lock on the file ``path`` (created) across processes and threads.

    ``flock`` locks belong to an open file, so two threads of one process, each with
    its own open, exclude each other too.
    """
    import fcntl

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)
