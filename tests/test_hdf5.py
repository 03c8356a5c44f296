"""SWIFT and Gadget HDF5: IC written and read back to float precision, units, shifts, format by content."""
import sys

import numpy as np
import pytest

from sphtest.errors import UserError
from sphtest.io import hdf5, snapshots, tipsy
from sphtest.io.units import Units

from synthetic_snapshots import sedov_scene, sedov_snapshot, sod_scene, sod_snapshot

h5py = pytest.importorskip("h5py", reason="h5py is the optional extra 'hdf5'")

GAS = ("mass", "rho", "temp", "hsmooth")


def _assert_same_gas(back, snap, rtol=2e-7):
    assert back.n_gas == snap.n_gas
    np.testing.assert_array_equal(back.gas_pos(), snap.gas_pos())  # float32 x + L/2 - L/2 is exact in double
    np.testing.assert_allclose(back.gas_vel(), snap.gas_vel(), rtol=0, atol=0)
    for name in GAS:
        np.testing.assert_allclose(back.gas[name], snap.gas[name], rtol=rtol, err_msg=name)


@pytest.mark.parametrize("flavour", hdf5.FLAVOURS)
@pytest.mark.parametrize("dim", [1, 3])
def test_sod_ic_round_trip_to_float_precision(tmp_path, flavour, dim):
    scene = sod_scene(0, dim=dim, box=(1.0, 0.125, 0.125) if dim == 3 else (1.0, 0.0, 0.0))
    snap = sod_snapshot(scene, 0.0, 64, ny=4 if dim == 3 else 1)
    scene["n_particles"] = snap.n_gas
    gamma_k = hdf5.kernel_gamma("cubic-spline", dim)
    path = tmp_path / "ic.hdf5"
    hdf5.write_ic(path, snap, scene, flavour=flavour, kernel_gamma_value=gamma_k)
    assert snapshots.detect(path) == flavour
    back = snapshots.read(path, scene, kernel_gamma=gamma_k)
    _assert_same_gas(back, snap)
    with h5py.File(path) as f:
        x = f["PartType0/Coordinates"][:]
        h = f["PartType0/SmoothingLength"][:]
        u = f["PartType0/InternalEnergy"][:]
    # The code's box is [0, L): shifted by L/2 along x, unused axes 0.
    assert x[:, 0].min() >= 0 and x[:, 0].max() < 1.0
    if dim == 1:
        assert not x[:, 1:].any()
    fball = 2 * snap.gas["hsmooth"].astype(float)
    np.testing.assert_allclose(h, fball / gamma_k if flavour == "swift" else fball, rtol=1e-7)
    units = Units.from_dict(scene["units"])
    np.testing.assert_allclose(u, units.u_from_T(snap.gas["temp"].astype(float), 1.4), rtol=1e-7)


def test_swift_units_group_holds_the_scene_units_in_cgs(tmp_path):
    scene = sod_scene(0)
    snap = sod_snapshot(scene, 0.0, 32)
    hdf5.write_ic(tmp_path / "ic.hdf5", snap, scene, kernel_gamma_value=1.732051)
    units = Units.from_dict(scene["units"])
    with h5py.File(tmp_path / "ic.hdf5") as f:
        grp = f["Units"].attrs
        assert grp["Unit length in cgs (U_L)"] == pytest.approx(0.02 * 3.085678e21, rel=1e-12)
        assert grp["Unit mass in cgs (U_M)"] == pytest.approx(1.96e4 * 1.99e33, rel=1e-12)
        assert grp["Unit time in cgs (U_t)"] == pytest.approx(units.time_s, rel=1e-12)
        assert list(f["Header"].attrs["NumPart_Total"]) == [32, 0, 0, 0, 0, 0]
        assert f["Header"].attrs["Dimension"] == 1


def _swift_like_snapshot(path, snap, scene, time, scale=1.0, kernel_gamma=1.825742, shuffle=None):
    """What SWIFT writes: plural names, Code = SWIFT, its Units (here ``scale`` times sphtest's length)."""
    units = Units.from_dict(scene["units"])
    cgs = hdf5.scene_cgs(units)
    n = snap.n_gas
    order = np.arange(n) if shuffle is None else shuffle
    box = np.asarray(scene["box"])
    with h5py.File(path, "w") as f:
        hdr = f.create_group("Header")
        hdr.attrs["BoxSize"] = box / scale
        hdr.attrs["Time"] = time
        hdr.attrs["Code"] = "SWIFT"
        hdr.attrs["Dimension"] = scene["dim"]
        hdr.attrs["NumPart_ThisFile"] = [n, 0, 0, 0, 0, 0, 0]
        hdr.attrs["NumFilesPerSnapshot"] = 1
        u = f.create_group("Units")
        u.attrs["Unit length in cgs (U_L)"] = cgs["length"] * scale
        u.attrs["Unit mass in cgs (U_M)"] = cgs["mass"]
        u.attrs["Unit time in cgs (U_t)"] = cgs["time"]
        f.create_group("HydroScheme").attrs["Kernel gamma"] = kernel_gamma
        p = f.create_group("PartType0")
        pos = (snap.gas_pos() + 0.5 * box) / scale
        p["Coordinates"] = pos[order]
        p["Velocities"] = (snap.gas_vel() / scale)[order]
        p["Masses"] = snap.gas["mass"][order]
        p["SmoothingLengths"] = (2 * snap.gas["hsmooth"] / kernel_gamma / scale)[order]
        p["InternalEnergies"] = (units.u_from_T(snap.gas["temp"].astype(float), scene["gamma"]) / scale ** 2)[order]
        p["Densities"] = (snap.gas["rho"] * scale ** 3)[order]
        p["ParticleIDs"] = (np.arange(n) + 1)[order]


def test_swift_snapshot_in_other_units_and_order_reads_in_sphtest_units(tmp_path):
    scene = sedov_scene(0, dim=3)
    snap = sedov_snapshot(scene, 0.05, 8)
    scene["n_particles"] = snap.n_gas
    path = tmp_path / "sedov_0001.hdf5"
    shuffle = np.random.default_rng(1).permutation(snap.n_gas)
    # Lengths in units 1000 times smaller than sphtest's, particles out of order, a quartic kernel.
    _swift_like_snapshot(path, snap, scene, 0.05, scale=1e-3, kernel_gamma=2.018932, shuffle=shuffle)
    assert snapshots.detect(path) == "swift"
    back = snapshots.read(path, scene)
    assert back.time == pytest.approx(0.05, rel=1e-12)
    np.testing.assert_allclose(back.gas_pos(), snap.gas_pos(), rtol=0, atol=1e-6)
    np.testing.assert_allclose(back.gas_vel(), snap.gas_vel(), rtol=1e-6, atol=1e-9)
    for name in GAS:
        np.testing.assert_allclose(back.gas[name], snap.gas[name], rtol=1e-6, err_msg=name)


def _gadget_snapshot(path, snap, scene, length_cm, nfiles=1, part=0, rows=None):
    box = np.asarray(scene["box"])
    units = Units.from_dict(scene["units"])
    rows = np.arange(snap.n_gas) if rows is None else rows
    with h5py.File(path, "w") as f:
        hdr = f.create_group("Header")
        hdr.attrs["BoxSize"] = box[0] * units.length_m * 100 / length_cm
        hdr.attrs["Time"] = 0.1
        hdr.attrs["NumPart_ThisFile"] = [len(rows), 0, 0, 0, 0, 0]
        hdr.attrs["NumFilesPerSnapshot"] = nfiles
        hdr.attrs["MassTable"] = [0.0] * 6
        par = f.create_group("Parameters")
        # Same time unit as sphtest's, other length and velocity units.
        par.attrs["UnitLength_in_cm"] = length_cm
        par.attrs["UnitMass_in_g"] = units.mass_kg * 1000
        par.attrs["UnitVelocity_in_cm_per_s"] = length_cm / units.time_s
        p = f.create_group("PartType0")
        r = units.length_m * 100 / length_cm
        p["Coordinates"] = ((snap.gas_pos() + 0.5 * box) * r)[rows]
        p["Velocities"] = (snap.gas_vel() * r)[rows]
        p["Masses"] = snap.gas["mass"][rows]
        p["SmoothingLength"] = (2 * snap.gas["hsmooth"] * r)[rows]
        p["InternalEnergy"] = (units.u_from_T(snap.gas["temp"].astype(float), scene["gamma"]) * r ** 2)[rows]
        p["Density"] = (snap.gas["rho"] / r ** 3)[rows]
        p["ParticleIDs"] = rows + 1


def _sedov_scene_in_thesis_units():
    scene = sedov_scene(0, dim=3)
    scene["units"] = Units(0.02, 1.96e4).as_dict()
    return scene


def test_gadget_snapshot_units_from_parameters_and_split_files(tmp_path):
    scene = _sedov_scene_in_thesis_units()
    snap = sedov_snapshot(scene, 0.1, 6)
    scene["n_particles"] = snap.n_gas
    half = snap.n_gas // 2
    idx = np.arange(snap.n_gas)
    _gadget_snapshot(tmp_path / "snap_003.0.hdf5", snap, scene, 3.0e21, nfiles=2, rows=idx[half:])
    _gadget_snapshot(tmp_path / "snap_003.1.hdf5", snap, scene, 3.0e21, nfiles=2, rows=idx[:half])
    assert snapshots.detect(tmp_path / "snap_003.0.hdf5") == "gadget"
    back = snapshots.read(tmp_path / "snap_003.0.hdf5", scene)
    np.testing.assert_allclose(back.gas_pos(), snap.gas_pos(), atol=1e-6)
    for name in GAS:
        np.testing.assert_allclose(back.gas[name], snap.gas[name], rtol=1e-6, err_msg=name)
    (tmp_path / "snap_003.1.hdf5").unlink()
    with pytest.raises(UserError, match="missing snap_003.1.hdf5"):
        snapshots.read(tmp_path / "snap_003.0.hdf5", scene)


def test_box_of_another_scene_is_refused(tmp_path):
    scene = _sedov_scene_in_thesis_units()
    snap = sedov_snapshot(scene, 0.1, 4)
    scene["n_particles"] = snap.n_gas
    _gadget_snapshot(tmp_path / "s.hdf5", snap, scene, 3.0e21)
    other = dict(scene, box=[2.0, 2.0, 2.0])
    with pytest.raises(UserError, match=r"s.hdf5: Header: BoxSize \[1, 1, 1\]"):
        snapshots.read(tmp_path / "s.hdf5", other)


def test_unknown_formats_get_one_line_naming_the_known_ones(tmp_path):
    junk = tmp_path / "notes.txt"
    junk.write_text("hello, this is not a snapshot at all\n")
    with pytest.raises(UserError) as err:
        snapshots.detect(junk)
    message = str(err.value)
    assert "\n" not in message and message.startswith(str(junk))
    assert "Tipsy, SWIFT HDF5 or Gadget-style HDF5" in message
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f["data"] = np.arange(3)
    with pytest.raises(UserError, match="HDF5 without Header and PartType0"):
        snapshots.detect(other)
    tipsy_path = tmp_path / "t.00001"
    tipsy.write(tipsy_path, sod_snapshot(sod_scene(16), 0.1, 16))
    assert snapshots.detect(tipsy_path) == "tipsy"


def test_without_h5py_the_error_names_the_extra(tmp_path, monkeypatch):
    scene = sod_scene(0)
    snap = sod_snapshot(scene, 0.0, 8)
    path = tmp_path / "ic.hdf5"
    hdf5.write_ic(path, snap, scene, kernel_gamma_value=1.732051)
    monkeypatch.setitem(sys.modules, "h5py", None)
    with pytest.raises(UserError, match=r"ic.hdf5: HDF5 snapshots need h5py.*pip install 'sphtest\[hdf5\]'"):
        snapshots.read(path, scene)


def test_compare_scores_a_swift_snapshot_as_its_tipsy_twin(tmp_path, capsys):
    import json

    from sphtest import cli
    from sphtest.io import scene as scenes

    nx = 2000
    scene = sod_scene(nx)
    scenes.write_scene(tmp_path / "sod.json", scene)
    snap = sod_snapshot(scene, 0.5 * scene["valid_until"], nx)
    tipsy.write(tmp_path / "sod.00020", snap)
    _swift_like_snapshot(tmp_path / "sod_0001.hdf5", snap, scene, float(snap.time), kernel_gamma=1.732051)
    records = {}
    for name in ("sod.00020", "sod_0001.hdf5"):
        with pytest.raises(SystemExit) as exit_info:
            cli.main(["compare", str(tmp_path / name), "--json", "-", "--plot", str(tmp_path / "figs")])
        assert exit_info.value.code == 0
        records[name] = json.loads(capsys.readouterr().out)[0]
    a, b = records["sod.00020"]["metrics"], records["sod_0001.hdf5"]["metrics"]
    assert set(a) == set(b)
    for key in a:
        if a[key] is not None:
            assert b[key] == pytest.approx(a[key], rel=1e-4, abs=1e-7), key
    assert records["sod_0001.hdf5"]["scene"]["sidecar"].endswith("sod.json")  # found by run name "sod"
    assert (tmp_path / "figs" / "sod_0001.hdf5.png").stat().st_size > 10_000
