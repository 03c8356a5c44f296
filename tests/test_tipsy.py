"""Tipsy I/O: the thesis's real files, byte-exact round trips, both byte orders, every bad input."""
import hashlib
import struct
import time
import tracemalloc

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sphtest.io import tipsy
from sphtest.errors import UserError

IC = "sod_ic_grid_isentrope_right.tipsy"
RELAXED = "sod_ic_grid_isentrope_right_relaxed1600.tipsy"


def sha256(path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def header_bytes(order, time_=0.0, n=0, ndim=3, nsph=0, ndark=0, nstar=0, pad=0) -> bytes:
    return struct.pack(order + "dIIIIII", time_, n, ndim, nsph, ndark, nstar, pad)


# ---------------------------------------------------------------- the thesis fixtures


@pytest.mark.parametrize("name, t", [(IC, 0.0), (RELAXED, 80.0)])
def test_thesis_files_header_and_geometry(thesis_dir, name, t):
    snap = tipsy.read(thesis_dir / name)
    assert (snap.n_gas, snap.n_dark, snap.n_star, snap.n) == (32768, 0, 0, 32768)
    assert snap.time == pytest.approx(t, abs=1e-9)
    assert snap.byteorder == "little" and not snap.double_pos and not snap.double_vel
    assert snap.gas.dtype.isnative and snap.gas.dtype["rho"] == np.float32
    mass = snap.gas["mass"].astype(np.float64)
    assert np.all(np.abs(mass * 128 ** 3 - 1) < 1e-6)
    pos = snap.gas_pos()
    assert pos.shape == (32768, 3) and pos.dtype == np.float64
    assert pos[:, 0].min() >= -0.5 and pos[:, 0].max() < 0.5
    assert np.abs(pos[:, 1:]).max() < 1 / 16
    hdr = tipsy.read_header(thesis_dir / name)
    assert (hdr["n_gas"], hdr["ndim"], hdr["byteorder"], hdr["pad"]) == (32768, 3, "little", 0)
    assert hdr["file_size"] == 32 + 32768 * 48


def test_thesis_ic_is_on_the_isentrope_at_rest(thesis_dir):
    g = tipsy.read(thesis_dir / IC).gas
    entropy = g["temp"].astype(np.float64) * g["rho"].astype(np.float64) ** (1 - 1.4)
    assert np.abs(entropy - 10.0).max() < 1e-5
    assert len(np.unique(g["hsmooth"])) == 1
    assert g["hsmooth"][0] == pytest.approx(0.0073772, rel=1e-5)
    assert not np.any(tipsy.read(thesis_dir / IC).gas_vel())


def test_thesis_relaxed_density_and_kernel_neighbour_number(thesis_dir):
    g = tipsy.read(thesis_dir / RELAXED).gas
    rho = g["rho"].astype(np.float64)
    assert round(rho.mean(), 3) == 0.998
    assert rho.std() == pytest.approx(0.0079, abs=1e-4)
    # hsmooth is fBall/2, and the support sphere holds nSmooth = 32 kernel-weighted neighbours
    n_kernel = 4 / 3 * np.pi * (2 * g["hsmooth"].astype(np.float64)) ** 3 * rho / g["mass"]
    assert abs(n_kernel.mean() - 32.0) < 1e-4
    assert np.percentile(np.abs(n_kernel - 32.0), 99) < 0.003
    assert np.abs(n_kernel - 32.0).max() < 0.004
    assert not np.any(g["metals"]) and not np.any(g["phi"])


@pytest.mark.parametrize("name", [IC, RELAXED])
def test_thesis_files_round_trip_byte_exact(thesis_dir, tmp_path, name):
    src = thesis_dir / name
    out = tmp_path / name
    tipsy.write(out, tipsy.read(src), byteorder="little")
    assert sha256(out) == sha256(src)
    # the default order is the one read
    tipsy.write(out, tipsy.read(src))
    assert sha256(out) == sha256(src)


def test_thesis_file_as_big_endian_reads_back_identical(thesis_dir, tmp_path):
    src = tipsy.read(thesis_dir / RELAXED)
    out = tmp_path / "big.tipsy"
    tipsy.write(out, src, byteorder="big")
    data = out.read_bytes()
    assert data[8:12] == struct.pack(">I", 32768) and data[12:16] == b"\x00\x00\x00\x03"
    # first gas record, XDR floats: mass then x
    assert data[32:36] == struct.pack(">f", src.gas["mass"][0])
    back = tipsy.read(out)
    assert back.byteorder == "big" and back.time == src.time
    assert back.gas.tobytes() == src.gas.tobytes()
    tipsy.write(tmp_path / "little.tipsy", back, byteorder="little")
    assert sha256(tmp_path / "little.tipsy") == sha256(thesis_dir / RELAXED)


# ---------------------------------------------------------------- random snapshots

finite32 = st.floats(-1e30, 1e30, allow_nan=False, width=32)


@st.composite
def snapshots(draw):
    double_pos = draw(st.booleans())
    double_vel = double_pos and draw(st.booleans())  # fio: double velocities only with double positions
    counts = [draw(st.integers(0, 12)) for _ in range(3)]
    seed = draw(st.integers(0, 2 ** 32 - 1))
    rng = np.random.default_rng(seed)
    blocks = []
    for make, n in zip((tipsy.make_gas, tipsy.make_dark, tipsy.make_star), counts):
        arr = make(n, double_pos, double_vel)
        for name in arr.dtype.names:
            arr[name] = rng.normal(scale=10.0 ** rng.integers(-6, 6), size=n)
        blocks.append(arr)
    return tipsy.Snapshot(time=draw(st.floats(-1e6, 1e6, allow_nan=False)), gas=blocks[0], dark=blocks[1],
                          star=blocks[2], byteorder="big", double_pos=double_pos, double_vel=double_vel,
                          pad=draw(st.sampled_from([0, 0xDEADBEEF, 7])))


@settings(max_examples=60, deadline=None)
@given(snapshots(), st.sampled_from(["big", "little"]))
def test_random_snapshots_round_trip_in_both_orders(snap, order):
    data = tipsy.to_bytes(snap, order)
    sizes = tipsy._record_sizes(snap.double_pos, snap.double_vel)
    assert len(data) == 32 + snap.n_gas * sizes[0] + snap.n_dark * sizes[1] + snap.n_star * sizes[2]
    back = tipsy.from_bytes(data)
    assert back.byteorder == order
    if snap.n:  # with no particles every layout has the same size
        assert (back.double_pos, back.double_vel) == (snap.double_pos, snap.double_vel)
        for a, b in ((snap.gas, back.gas), (snap.dark, back.dark), (snap.star, back.star)):
            assert a.tobytes() == b.tobytes()
    assert back.time == snap.time and back.pad == snap.pad
    assert tipsy.to_bytes(back, order) == data


def test_big_endian_gas_dark_star_file_round_trips(tmp_path):
    rng = np.random.default_rng(1)
    gas, dark, star = tipsy.make_gas(5), tipsy.make_dark(3), tipsy.make_star(4)
    for arr in (gas, dark, star):
        for name in arr.dtype.names:
            arr[name] = rng.uniform(-1, 1, len(arr))
    snap = tipsy.Snapshot(1.25, gas, dark, star)  # byteorder "big" by default, as pkdgrav3
    path = tmp_path / "mixed.tipsy"
    tipsy.write(path, snap)
    raw = path.read_bytes()
    assert struct.unpack(">dIIIIII", raw[:32]) == (1.25, 12, 3, 5, 3, 4, 0)
    assert len(raw) == 32 + 5 * 48 + 3 * 36 + 4 * 44
    # the star block is last: its final float is the last star's phi
    assert raw[-4:] == struct.pack(">f", star["phi"][-1])
    back = tipsy.read(path)
    assert (back.n_gas, back.n_dark, back.n_star, back.byteorder) == (5, 3, 4, "big")
    assert back.dark.tobytes() == dark.tobytes() and back.star.tobytes() == star.tobytes()


@pytest.mark.parametrize("double_vel", [False, True])
def test_double_positions_detected_from_file_size(tmp_path, double_vel):
    x = np.array([0.1 + 1e-12, -0.3, 0.25])  # not representable in float32
    snap = tipsy.gas_snapshot(0.5, 1.0, x, vel=x, double_pos=True, double_vel=double_vel)
    path = tmp_path / "double.tipsy"
    tipsy.write(path, snap, byteorder="little")
    assert path.stat().st_size == 32 + 3 * (48 + 12 + 12 * double_vel)
    back = tipsy.read(path)
    assert back.double_pos and back.double_vel == double_vel
    assert back.gas.dtype["x"] == np.float64
    # compare as Python floats: numpy 2 would compare a float32 against a float in float32
    assert float(back.gas["x"][0]) == 0.1 + 1e-12
    assert (float(back.gas["vx"][0]) == 0.1 + 1e-12) == double_vel
    assert tipsy.read_header(path)["double_pos"]


def test_junk_pad_is_ignored_and_kept(tmp_path):
    snap = tipsy.gas_snapshot(0.0, 1.0, np.zeros((2, 3)))
    snap.pad = 0xDEADBEEF  # extended counts would not add up: readers ignore it, as fio does
    path = tmp_path / "pad.tipsy"
    tipsy.write(path, snap)
    hdr = tipsy.read_header(path)
    assert hdr["n_gas"] == 2 and hdr["pad"] == 0xDEADBEEF


def test_pad_that_would_fake_high_counts_is_not_written():
    snap = tipsy.gas_snapshot(0.0, 1.0, np.zeros((2, 3)))
    snap.pad = 0x0101  # would read as 2^32 + 2 bodies, 2^32 + 2 gas
    assert struct.unpack("<dIIIIII", tipsy.to_bytes(snap, "little")[:32])[6] == 0


def test_pad_extension_gives_40_bit_counts():
    assert tipsy.pad_for_counts(2 ** 32 + 5, 0, 0) == 0x0101
    assert tipsy.pad_for_counts(1, 2 ** 33, 3 * 2 ** 32) == (5 | 0x020000 | 0x03000000)
    head = header_bytes("<", n=5, nsph=5, pad=0x0101)
    with pytest.raises(UserError, match=r"4294967301 gas .* truncated|truncated.*4294967301 gas"):
        tipsy.from_bytes(head + b"\0" * 48 * 5, name="big.tipsy")


def test_gas_snapshot_pads_missing_coordinates_and_broadcasts():
    snap = tipsy.gas_snapshot(2.0, 0.5, [[0.1, 0.2], [0.3, 0.4]], vel=[1.0, 2.0], temp=10.0, rho=[1.0, 2.0])
    assert np.allclose(snap.gas_pos(), [[0.1, 0.2, 0], [0.3, 0.4, 0]])
    assert np.allclose(snap.gas_vel(), [[1, 0, 0], [2, 0, 0]])
    assert np.all(snap.gas["mass"] == 0.5) and np.all(snap.gas["temp"] == 10.0)
    assert list(snap.gas["rho"]) == [1.0, 2.0] and not snap.gas["hsmooth"].any()
    assert (snap.n_dark, snap.n_star, snap.byteorder) == (0, 0, "big")
    with pytest.raises(ValueError, match="pos"):
        tipsy.gas_snapshot(0.0, 1.0, np.zeros((3, 4)))


def test_failed_write_leaves_existing_file_alone(tmp_path):
    path = tmp_path / "keep.tipsy"
    tipsy.write(path, tipsy.gas_snapshot(0.0, 1.0, np.zeros((4, 3))))
    before = path.read_bytes()
    with pytest.raises(ValueError, match="byteorder"):
        tipsy.write(path, tipsy.gas_snapshot(0.0, 1.0, np.zeros((9, 3))), byteorder="middle")
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.tipsy"]


# ---------------------------------------------------------------- bad input


def write_raw(tmp_path, data: bytes, name="bad.tipsy"):
    path = tmp_path / name
    path.write_bytes(data)
    return path


def test_missing_file(tmp_path):
    path = tmp_path / "nope.tipsy"
    with pytest.raises(UserError, match=r"nope\.tipsy: no such file; expected a Tipsy snapshot"):
        tipsy.read(path)
    with pytest.raises(UserError, match="no such file"):
        tipsy.read_header(path)


def test_file_shorter_than_header(tmp_path):
    path = write_raw(tmp_path, b"0123456789")
    with pytest.raises(UserError, match=r"bad\.tipsy: header: file has 10 bytes; expected at least the 32-byte"):
        tipsy.read(path)


def test_not_tipsy_in_either_byte_order(tmp_path):
    path = write_raw(tmp_path, b"#!/bin/sh\necho this is a script, not tipsy\n")
    with pytest.raises(UserError) as err:
        tipsy.read(path)
    msg = str(err.value)
    assert msg.startswith(f"{path}: header: not a Tipsy header in either byte order")
    assert "little-endian ndim=" in msg and "big-endian ndim=" in msg and "expected 1 <= ndim <= 3" in msg
    assert "\n" not in msg


def test_counts_that_do_not_add_up(tmp_path):
    path = write_raw(tmp_path, header_bytes("<", n=10, nsph=5, ndark=2) + b"\0" * 400)
    with pytest.raises(UserError, match=r"bad\.tipsy: header \(little-endian\): counts do not add up: "
                                        r"nbodies 10 != nsph 5 \+ ndark 2 \+ nstar 0"):
        tipsy.read(path)


def test_truncated_by_one_byte(tmp_path, thesis_dir):
    path = write_raw(tmp_path, (thesis_dir / IC).read_bytes()[:-1])
    with pytest.raises(UserError, match=r"bad\.tipsy: records: file is truncated: 32768 gas \+ 0 dark \+ 0 star "
                                        r"particles need 1572896 bytes, found 1572895 \(1 missing\)"):
        tipsy.read(path)


def test_one_trailing_byte(tmp_path, thesis_dir):
    path = write_raw(tmp_path, (thesis_dir / IC).read_bytes() + b"\0")
    with pytest.raises(UserError, match=r"bad\.tipsy: records: 1 trailing byte after the last record "
                                        r"\(32768 gas .* end at byte 1572896, file has 1572897\)"):
        tipsy.read(path)


def test_size_between_float_and_double_layouts_is_refused(tmp_path):
    # 2 gas: float 128 bytes, double positions 152: 140 is neither
    path = write_raw(tmp_path, header_bytes(">", n=2, nsph=2) + b"\0" * 108)
    with pytest.raises(UserError, match=r"12 trailing bytes .*expected 128 bytes \(float32\), 152 \(double positions\)"):
        tipsy.read(path)


def test_absurd_count_fails_fast_without_allocating(tmp_path):
    path = write_raw(tmp_path, header_bytes(">", n=2 ** 31, nsph=2 ** 31) + b"\0" * 68)
    tracemalloc.start()
    t0 = time.perf_counter()
    try:
        with pytest.raises(UserError, match=r"bad\.tipsy: records: file is truncated: 2147483648 gas .*found 100"):
            tipsy.read(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert time.perf_counter() - t0 < 0.5
    assert peak < 1_000_000  # 2^31 gas records would be 96 GiB


def test_check_finite_names_first_particle_and_field(tmp_path):
    snap = tipsy.gas_snapshot(0.0, 1.0, np.zeros((10, 3)), rho=1.0)
    snap.gas["rho"][7] = np.nan
    snap.gas["temp"][3] = np.inf
    path = tmp_path / "nan.tipsy"
    tipsy.write(path, snap)
    back = tipsy.read(path)  # not an error for read
    assert np.isnan(back.gas["rho"][7])
    with pytest.raises(UserError, match=r"nan\.tipsy: gas particle 3: temp is inf; expected a finite number"):
        tipsy.check_finite(back, path)
    back.gas["temp"][3] = 1.0
    with pytest.raises(UserError, match=r"gas particle 7: rho is nan"):
        tipsy.check_finite(back, path)
    back.gas["rho"][7] = 1.0
    tipsy.check_finite(back, path)  # clean now


# ---------------------------------------------------------------- other readers


@pytest.mark.filterwarnings("ignore:No readable param file")
def test_pynbody_reads_what_we_write(tmp_path, thesis_dir):
    pynbody = pytest.importorskip("pynbody", reason="pynbody not installed; it is an optional cross-check")
    src = tipsy.read(thesis_dir / RELAXED)
    for order in ("big", "little"):
        path = tmp_path / order / "snap.tipsy"
        tipsy.write(path, src, byteorder=order)
        sim = pynbody.load(str(path))
        assert len(sim.gas) == 32768 and len(sim.dm) == 0
        assert np.allclose(np.asarray(sim.gas["rho"]), src.gas["rho"])
        assert np.allclose(np.asarray(sim.gas["pos"]), src.gas_pos())
        assert np.allclose(np.asarray(sim.gas["eps"]), src.gas["hsmooth"])  # pynbody's name for hsmooth


@pytest.mark.filterwarnings("ignore:No readable param file")
def test_we_read_what_pynbody_writes(tmp_path):
    pynbody = pytest.importorskip("pynbody", reason="pynbody not installed; it is an optional cross-check")
    rng = np.random.default_rng(3)
    sim = pynbody.new(gas=10, dm=4)
    sim.properties["time"] = 1.5
    pos = rng.uniform(-0.5, 0.5, (14, 3))
    sim.gas["pos"] = pos[:10]
    sim.dm["pos"] = pos[10:]
    sim.gas["rho"] = rng.uniform(1, 2, 10)
    path = tmp_path / "pyn.tipsy"
    sim.write(fmt=pynbody.snapshot.tipsy.TipsySnap, filename=str(path))
    snap = tipsy.read(path)
    assert (snap.n_gas, snap.n_dark, snap.n_star) == (10, 4, 0)
    assert snap.byteorder == "big"  # pynbody writes new snapshots big-endian on little-endian hosts
    # pynbody 2.0.0 (the last for Python 3.10) writes 1.0 for a plain float time; later ones the time.
    written = np.frombuffer(path.read_bytes()[:8], dtype=">f8")[0]
    assert snap.time == written
    if tuple(int(v) for v in pynbody.__version__.split(".")[:2]) >= (2, 1):
        assert snap.time == pytest.approx(1.5)
    assert np.allclose(snap.gas_pos(), pos[:10], atol=1e-7)
    assert np.allclose(np.column_stack([snap.dark[c] for c in "xyz"]), pos[10:], atol=1e-7)
    assert np.allclose(snap.gas["rho"], np.asarray(sim.gas["rho"]))
