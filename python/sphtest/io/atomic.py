"""Atomic file writes: write to a temporary name beside the target, then rename."""
from __future__ import annotations

import contextlib
import os
import re
import tempfile
from pathlib import Path

from ..errors import UserError
from .files import os_error_reason

_TEMP_SUFFIX = ".tmp"


def temporary_pattern(targets: str) -> re.Pattern:
    """What the temporaries of the targets matching the regular expression ``targets`` are called
    (``.{target}.XXXXXXXX.tmp``, as :func:`atomic_open` makes them)."""
    return re.compile(rf"\.(?:{targets})\.[A-Za-z0-9_]{{8}}{re.escape(_TEMP_SUFFIX)}")


@contextlib.contextmanager
def atomic_path(path):
    """A temporary path beside ``path``; on success it is renamed over ``path``.

    On any exception the temporary is removed and ``path`` is left untouched, so an
    interrupted write never leaves a half-written file under a real name. A failure
    of the file system (full, read-only, a folder in the way) is a UserError naming
    ``path``; a process killed mid-write leaves its temporary behind, which the next
    writer may clear with :func:`remove_stale`. For writers that open files by name
    (h5py); :func:`atomic_open` gives an open file.
    """
    path = Path(path)
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        if path.is_dir():
            raise IsADirectoryError(21, "Is a directory", str(path))
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=_TEMP_SUFFIX, dir=path.parent)
        os.close(fd)
        # mkstemp makes the file 0600; give it the permissions a plain open() would.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException as err:
        if tmp is not None:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
        if isinstance(err, OSError):
            raise UserError(f"{path}: cannot write: {os_error_reason(err)}") from None
        raise


@contextlib.contextmanager
def atomic_open(path, mode: str = "wb"):
    """Open a temporary file next to ``path``; on success rename it over ``path`` (see :func:`atomic_path`)."""
    with atomic_path(path) as tmp:
        with open(tmp, mode) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())


def remove_stale(folder, targets: str) -> list[Path]:
    """Remove the temporaries that killed writers of the targets matching the regular expression
    ``targets`` (file names) left in ``folder``.

    Only safe while no other process writes those targets (the caller holds their lock).
    """
    pattern = temporary_pattern(targets)
    removed = []
    with contextlib.suppress(OSError):
        for entry in os.scandir(folder):
            if pattern.fullmatch(entry.name):
                with contextlib.suppress(OSError):
                    os.unlink(entry.path)
                    removed.append(Path(entry.path))
    return removed


def write_text(path, text: str) -> None:
    with atomic_open(path, "w") as fh:
        fh.write(text)


def write_bytes(path, data: bytes) -> None:
    with atomic_open(path, "wb") as fh:
        fh.write(data)


def link_or_copy(src, dst) -> None:
    """``dst`` as a hard link to ``src`` (replacing it), or a copy where links are not possible."""
    import shutil

    src, dst = Path(src), Path(dst)
    with contextlib.suppress(FileNotFoundError):
        dst.unlink()
    try:
        os.link(src, dst)
    except OSError:
        shutil.copy2(src, dst)
