"""Input that is not a regular file, or promises more than it holds, and file systems that refuse
to write: each gets one line naming the file and what was expected, at once, from every verb."""
import errno
import os
import re
import struct
import time

import numpy as np
import pytest

from conftest import one_line_error
from sphtest.errors import UserError
from sphtest.io import atomic, files, params, tipsy

ROOT = os.geteuid() == 0


def small_snapshot(path, n=50, time_=0.0):
    x = (np.arange(n) + 0.5) / n - 0.5
    tipsy.write(path, tipsy.gas_snapshot(time_, np.full(n, 1.0 / n), x[:, None], temp=np.full(n, 10.0)))


# -- not a regular file ----------------------------------------------------------------------

def special_files(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    folder = tmp_path / "folder"
    folder.mkdir()
    return {"FIFO (named pipe)": fifo, "character device": "/dev/zero", "folder": folder}


@pytest.mark.parametrize("reader, what", [
    (params.load, "a pkdgrav3 parameter file"),
    (tipsy.read, "a Tipsy snapshot"),
    (tipsy.read_header, "a Tipsy snapshot"),
])
def test_special_files_are_refused_at_once_not_read(tmp_path, reader, what):
    for kind, path in special_files(tmp_path).items():
        start = time.perf_counter()
        with pytest.raises(UserError) as err:
            reader(path)
        assert time.perf_counter() - start < 10.0  # a FIFO without a writer is not waited for (forever)
        assert str(err.value) == f"{path}: a {kind}; expected {what} (a regular file)" \
            or str(err.value) == f"{path}: {kind}; expected {what} (a regular file)", str(err.value)


@pytest.mark.parametrize("verb, name", [(["check"], "x.par"), (["run"], "x.par"), (["chart"], "results.csv")])
def test_every_verb_refuses_a_fifo_in_one_line(tmp_path, capsys, verb, name):
    fifo = tmp_path / name
    os.mkfifo(fifo)
    line = one_line_error(capsys, verb + [str(fifo)])
    assert f"{fifo}: a FIFO (named pipe); expected" in line


def test_sidecar_suite_and_sweep_files_must_be_regular(tmp_path, capsys):
    fifo = tmp_path / "s.json"
    os.mkfifo(fifo)
    assert "a FIFO" in one_line_error(capsys, ["analytic", "sod", "--ic", str(fifo), "-t", "0.1"])
    toml = tmp_path / "s.toml"
    os.mkfifo(toml)
    assert f"{toml}: a FIFO (named pipe); expected a TOML sweep file" in one_line_error(capsys, ["sweep", str(toml)])
    assert f"{toml}: a FIFO (named pipe); expected a TOML suite file" in one_line_error(capsys, ["suite", str(toml)])


def test_parameter_file_size_is_checked_before_reading(tmp_path):
    big = tmp_path / "big.par"
    with open(big, "wb") as fh:  # sparse: a 2 GB file that costs nothing on disk
        fh.truncate(2 << 30)
    start = time.process_time()  # reading 2 GB would take seconds of this process's CPU
    with pytest.raises(UserError, match=rf"{big}: {2 << 30} bytes; expected a pkdgrav3 parameter file of at "
                                        r"most 1000000 bytes"):
        params.load(big)
    assert time.process_time() - start < 1.0


# -- Tipsy files that promise more than they hold --------------------------------------------

def sparse_tipsy(path, n_gas):
    """A consistent header for ``n_gas`` particles and nothing written after it (a hole)."""
    with open(path, "wb") as fh:
        fh.write(struct.pack(">dIIIIII", 0.0, n_gas, 3, n_gas, 0, 0, 0))
        fh.truncate(32 + 48 * n_gas)


def test_sparse_tipsy_with_a_consistent_header_is_refused_before_allocating(tmp_path):
    path = tmp_path / "sparse.tipsy"
    sparse_tipsy(path, 178_956_970)  # 8 GiB of records that were never written
    if files.first_hole(os.open(path, os.O_RDONLY), path.stat().st_size) is None:
        pytest.skip("this file system does not report holes (SEEK_HOLE)")
    start = time.process_time()  # allocating and reading 8 GiB would take far more
    with pytest.raises(UserError) as err:
        tipsy.read(path)
    assert time.process_time() - start < 1.0
    assert re.fullmatch(rf"{path}: records: the file is sparse: the bytes from \d+ on were never written "
                        rf"\(a hole in a {path.stat().st_size}-byte file\); expected a Tipsy file written in full",
                        str(err.value)), str(err.value)


def test_snapshot_larger_than_memory_is_refused_from_its_size(tmp_path, monkeypatch):
    path = tmp_path / "a.tipsy"
    small_snapshot(path, n=1000)
    monkeypatch.setattr(files, "memory_available", lambda: 10_000)
    with pytest.raises(UserError, match=r"a\.tipsy: records: 1000 gas \+ 0 dark \+ 0 star particles need "
                                        r"0\.00 GiB of memory and 0\.00 GiB is available; expected a snapshot "
                                        "that fits in memory"):
        tipsy.read(path)
    monkeypatch.setattr(files, "memory_available", lambda: None)  # unknown: read
    assert tipsy.read(path).n_gas == 1000


def test_pieces_read_give_the_same_records(tmp_path, monkeypatch):
    path = tmp_path / "a.tipsy"
    small_snapshot(path, n=1000)
    whole = tipsy.read(path)
    monkeypatch.setattr(tipsy, "_PIECE", 100)  # 48000 bytes of gas in 480 pieces
    pieces = tipsy.read(path)
    assert pieces.gas.tobytes() == whole.gas.tobytes() and pieces.gas.dtype.isnative


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_non_finite_header_time_is_refused(tmp_path, bad):
    path = tmp_path / "t.tipsy"
    small_snapshot(path)
    data = bytearray(path.read_bytes())
    data[:8] = struct.pack(">d", bad)
    path.write_bytes(bytes(data))
    with pytest.raises(UserError, match=rf"t\.tipsy: header \(big-endian\): time is {bad}; expected a finite time"):
        tipsy.read(path)


# -- file systems that refuse to write ---------------------------------------------------------

def fail_with(monkeypatch, code, where="write"):
    """Make atomic writes fail as a file system with ``code`` (ENOSPC...) would."""
    def refuse(*args, **kwargs):
        raise OSError(code, os.strerror(code))
    monkeypatch.setattr(os, "fsync" if where == "write" else where, refuse)


@pytest.mark.parametrize("code, reason", [
    (errno.ENOSPC, "no space left on its file system; expected free space"),
    (errno.EROFS, "the file system is read-only; expected a writable folder"),
    (errno.EDQUOT, "disk quota exceeded; expected free space"),
])
def test_failed_atomic_write_names_the_target_and_leaves_nothing(tmp_path, monkeypatch, code, reason):
    target = tmp_path / "out.csv"
    target.write_text("old\n")
    fail_with(monkeypatch, code)
    with pytest.raises(UserError) as err:
        atomic.write_text(target, "new\n")
    assert str(err.value) == f"{target}: cannot write: {reason}"
    assert target.read_text() == "old\n" and sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]


def test_a_folder_where_a_file_goes_is_named(tmp_path):
    (tmp_path / "x.csv").mkdir()
    with pytest.raises(UserError, match=r"x\.csv: cannot write: is a folder; expected a file"):
        atomic.write_text(tmp_path / "x.csv", "a")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.csv"]


@pytest.mark.parametrize("argv", [
    ["analytic", "sod", "-t", "0.1", "-o", "{d}/x.csv"],
    ["analytic", "sod", "-t", "0.1", "--plot", "{d}/x.png"],
    ["relax", "--shape", "16", "--box", "1", "--steps", "1", "--quiet", "-o", "{d}/g.tipsy"],
])
def test_disk_full_is_one_line_from_the_verbs(tmp_path, monkeypatch, capsys, argv):
    monkeypatch.chdir(tmp_path)
    fail_with(monkeypatch, errno.ENOSPC)
    line = one_line_error(capsys, [a.format(d=tmp_path / "out") for a in argv])
    assert line.endswith(": cannot write: no space left on its file system; expected free space"), line
    assert str(tmp_path / "out") in line


@pytest.mark.skipif(not ROOT, reason="mounting a tiny or read-only tmpfs needs root")
@pytest.mark.parametrize("options, reason", [
    ("size=16k", "no space left on its file system; expected free space"),
    ("ro,size=16k", "the file system is read-only; expected a writable folder"),
])
def test_real_full_and_read_only_file_systems(tmp_path, capsys, options, reason):
    mount = tmp_path / "mnt"
    mount.mkdir()
    if os.system(f"mount -t tmpfs -o {options} tmpfs {mount} 2>/dev/null") != 0:
        pytest.skip("mount -t tmpfs failed (no privilege in this container)")
    try:
        line = one_line_error(capsys, ["relax", "--shape", "512", "--box", "1", "--steps", "1", "--quiet",
                                       "-o", str(mount / "g.tipsy")])
        assert reason in line and str(mount) in line, line
        assert [p for p in mount.iterdir() if p.name.endswith(".tmp")] == []
    finally:
        os.system(f"umount {mount}")
