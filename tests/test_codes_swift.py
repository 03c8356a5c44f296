"""The SWIFT driver: build options read from the binary, the parameter mapping, the HDF5 IC, and a
fake SWIFT (sphtest's engine behind SWIFT's file formats) run end to end through `sphtest run --code swift`."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from sphtest.codes import base, external, swift
from sphtest.io import hdf5, tipsy

from code_helpers import SWIFT_1D, SWIFT_3D_53, fake_code, lattice_sod
from conftest import sphtest_env

pytest.importorskip("h5py", reason="h5py is the optional extra 'hdf5'")

GREETING = """ Version : 2026.04
 Revision: 8a8f0d79, Branch: master, Date: today
 Config. options: '--with-hydro-dimension=2 --with-adiabatic-index=7/5 --with-hydro=minimal --enable-mpi=no'
 CFLAGS  : '-O3 -march=znver3'
"""


def test_build_options_are_read_from_the_greeting_with_configure_defaults():
    version, build = swift.parse_build(GREETING)
    assert version == "2026.04 (8a8f0d79)"
    assert build["dimension"] == 2 and build["adiabatic_index"] == "7/5" and build["gamma"] == 1.4
    assert build["hydro"] == "minimal" and build["kernel"] == "cubic-spline"  # configure's default kernel
    assert build["cflags"] == "-O3 -march=znver3"
    assert swift.parse_build("no greeting here") == (None, {})


def test_resolution_eta_gives_the_neighbour_number_swift_measures():
    # SWIFT's own example: 1.2348 is 48 neighbours with the 3D cubic spline.
    assert swift.resolution_eta(48, 3, 1.825742) == pytest.approx(1.2348, abs=1e-4)
    for dim in (1, 2, 3):
        eta = swift.resolution_eta(32, dim, hdf5.kernel_gamma("cubic-spline", dim))
        volume = {1: 2.0, 2: math.pi, 3: 4 * math.pi / 3}[dim]
        assert volume * (hdf5.kernel_gamma("cubic-spline", dim) * eta) ** dim == pytest.approx(32)


@pytest.fixture
def tube3d(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    files = lattice_sod(tmp_path / "sim", 3, 16, 10, 5, cross=8)
    return external.load_run(files.par, ["--set", "dEtaCourant=0.3", "--set", "bSphRungLimiter=0"], 2)


def _binary(config):
    version, build = swift.parse_build(f" Version : x\n Config. options: '{config}'\n")
    return base.Binary("swift", "/opt/swift", "test", version, build)


def test_mapping_of_a_3d_tube(tube3d):
    binary = _binary("--with-hydro-dimension=3 --with-adiabatic-index=7/5 --with-hydro=minimal")
    assert swift.DRIVER.cannot_run(tube3d, binary) is None
    rows, sections, flags = swift.DRIVER.settings(tube3d, binary)
    by_name = {r.sphtest: r for r in rows}
    sph = sections["SPH"]
    assert sph["CFL_condition"] == pytest.approx(0.3 / 4)
    assert sph["viscosity_alpha"] == 1.5                      # the thesis's alpha, constant in Minimal
    assert sph["resolution_eta"] == pytest.approx(swift.resolution_eta(32, 3, 1.825742))
    # a box 1/4 wide: 3 top-level cells of h_max * kernel_gamma * 1.1 across it
    assert tube3d.scene["box"][1] == 0.25
    assert sph["h_max"] * 1.825742 * 1.1 * 3 <= 0.25 < sph["h_max"] * 1.825742 * 1.1 * 3 * 1.01
    assert sections["Scheduler"]["max_top_level_cells"] == 128
    assert sections["TimeIntegration"]["time_end"] == pytest.approx(0.1)
    assert sections["TimeIntegration"]["dt_max"] == 0.01
    assert flags == []                                        # bSphRungLimiter = 0: no --limiter
    unmapped = {r.sphtest for r in rows if r.unmapped}
    assert {"dConstBeta", "dEta", "bGasIsentropic"} <= unmapped
    assert "dSphConductivity" not in unmapped                 # 0 and Minimal has none: the same
    assert by_name["dConstBeta"].note.startswith("SWIFT's signal-velocity viscosity fixes beta = 3")
    units = sections["InternalUnitSystem"]
    assert units["UnitLength_in_cgs"] == pytest.approx(0.02 * 3.085678e21)


@pytest.mark.parametrize("conductivity", [0.0, 1.0])
def test_sphenix_without_conductivity_holds_its_diffusion_switch_at_zero(tmp_path, monkeypatch, conductivity):
    # SPHENIX's switch raises diffusion_alpha at a contact whatever it starts from: a file
    # that asks for no conductivity needs the switch's ceiling at 0; one with it keeps the switch.
    monkeypatch.chdir(tmp_path)
    files = lattice_sod(tmp_path / "sim", 3, 16, 10, 5, cross=8)
    run = external.load_run(files.par, ["--set", f"dSphConductivity={conductivity}"], 2)
    binary = _binary("--with-hydro-dimension=3 --with-adiabatic-index=7/5 --with-hydro=sphenix")
    rows, sections, _ = swift.DRIVER.settings(run, binary)
    sph = sections["SPH"]
    row = next(r for r in rows if r.sphtest == "dSphConductivity")
    assert sph["diffusion_alpha"] == conductivity and not row.unmapped
    if conductivity == 0:
        assert sph["diffusion_alpha_max"] == 0.0 and row.code == "SPH:diffusion_alpha_max"
    else:
        assert "diffusion_alpha_max" not in sph and "switch then moves it" in row.note
    # Not in the file: SPHENIX runs its own switch, as SWIFT's users run it.
    rows, sections, _ = swift.DRIVER.settings(external.load_run(files.par, [], 2), binary)
    assert sections["SPH"]["diffusion_alpha"] == 0.0 and "diffusion_alpha_max" not in sections["SPH"]


@pytest.mark.parametrize("config, reason", [
    ("--with-hydro-dimension=1 --with-adiabatic-index=7/5", "is built for 1D (--with-hydro-dimension=1); the scene is 3D"),
    ("--with-adiabatic-index=5/3", "is built for gamma 5/3 (--with-adiabatic-index); the scene needs 7/5"),
    ("--with-adiabatic-index=7/5 --with-kernel=wendland-C2", "iKernelType = 0 needs --with-kernel=cubic-spline"),
])
def test_a_build_that_cannot_run_the_scene_says_which_option(tube3d, config, reason):
    assert reason in swift.DRIVER.cannot_run(tube3d, _binary(config))


def test_prepare_writes_an_ic_that_reads_back_as_the_tipsy_ic(tube3d, tmp_path):
    binary = _binary("--with-adiabatic-index=7/5")
    plan = swift.DRIVER.prepare(tube3d, binary, tmp_path)
    ic = tipsy.read(tube3d.ic_path)
    back = hdf5.read(tmp_path / "sim_ic.hdf5", tube3d.scene, kernel_gamma_value=1.825742)
    np.testing.assert_array_equal(back.gas_pos(), ic.gas_pos())
    for name in ("mass", "rho", "temp", "hsmooth"):
        np.testing.assert_allclose(back.gas[name], ic.gas[name], rtol=2e-7, err_msg=name)
    text = (tmp_path / "sim.yml").read_text()
    assert "output_list: sim_outputs.txt" in text and "file_name: sim_ic.hdf5" in text
    assert (tmp_path / "sim_outputs.txt").read_text().split() == ["#", "Time", "0.05", "0.1"]
    assert plan.argv[1:4] == ["--hydro", "--threads=2", "sim.yml"]


def _run(argv, cwd, **env):
    return subprocess.run([sys.executable, "-m", "sphtest.cli", *map(str, argv)], cwd=cwd, capture_output=True,
                          text=True, env=sphtest_env(**env), timeout=300)


@pytest.fixture
def sod1d(tmp_path):
    out = _run(["ic", "sod", "--preset", "ci", "-o", "sod", "--quiet"], tmp_path)
    assert out.returncode == 0, out.stderr
    return tmp_path


def _metrics(folder, snap):
    out = _run(["compare", snap, "--ic", "sod.json", "--json", "-", "--quiet"], folder)
    assert out.returncode in (0, 1), out.stderr
    return json.loads(out.stdout)[0]


def test_fake_swift_end_to_end_matches_the_builtin_run(sod1d):
    bins = sod1d / "bins"
    fake_code(bins, "swift", "swift-1d", SWIFT_1D)
    fake_code(bins, "swift", "swift-3d", SWIFT_3D_53)
    sets = ["--set", "nSteps=40", "--set", "iOutInterval=20", "--set", "bSphAccelStep=0"]
    swift_dir, builtin_dir = sod1d / "swift", sod1d / "builtin"
    for d in (swift_dir, builtin_dir):
        d.mkdir()
        for suffix in (".tipsy", ".par", ".json"):
            (d / f"sod{suffix}").write_bytes((sod1d / f"sod{suffix}").read_bytes())
    # dEtaCourant 0.4 is CFL 0.1: the fake runs sphtest's engine at 4 CFL, beta = 2 alpha, no accel step.
    out = _run(["run", "sod.par", *sets, "--code", "swift", "--code-path", bins, "--threads", "1"], swift_dir)
    assert out.returncode == 0, out.stderr
    record = json.loads((swift_dir / "sod.run.json").read_text())
    assert record["status"] == "ok" and record["binary"].endswith("swift-1d")   # the 3D one does not fit
    assert record["build"]["dimension"] == 1 and record["version"].startswith("0.0-fake")
    assert [s["step"] for s in record["snapshots"]] == [20, 40]
    assert [s["file"] for s in record["snapshots"]] == ["sod_0000.hdf5", "sod_0001.hdf5"]
    assert record["cost"]["steps"] == 40 and record["cost"]["particle_updates"] > 40 * 225
    assert any(line.startswith("dConstBeta") for line in record["unmapped"])
    out = _run(["run", "sod.par", *sets, "--threads", "1", "-q"], builtin_dir)
    assert out.returncode == 0, out.stderr
    ours, theirs = _metrics(builtin_dir, "sod.00040"), _metrics(swift_dir, "sod_0001.hdf5")
    assert theirs["code"] == "swift"
    # The same engine behind SWIFT's formats: the particles agree to float32 precision, but SWIFT's
    # positions are doubles and one of the 112 particles in the compared window sits on its edge, a
    # percent on the L1 means (a wrong unit, shift or kernel_gamma moves them by far more).
    assert theirs["details"]["n_window"] - ours["details"]["n_window"] in (-1, 0, 1)
    for key in ("L1_rho", "L1_P", "L1_v", "shock_pos_err", "plateau_P_err"):
        assert theirs["metrics"][key] == pytest.approx(ours["metrics"][key], rel=0.03, abs=0.01), key


def test_fake_swift_hang_crash_and_not_applicable_are_recorded(sod1d):
    bins = sod1d / "bins"
    fake = fake_code(bins, "swift", "swift-1d", SWIFT_1D)
    out = _run(["run", "sod.par", "--code", "swift", "--code-path", fake, "--stall", "3", "--set", "nSteps=5"],
               sod1d, FAKE_HANG="1")
    assert out.returncode == external.EXIT_CODES["hang"], out.stderr
    record = json.loads((sod1d / "sod.run.json").read_text())
    assert record["status"] == "hang" and "no new output, log line or snapshot for 3 s" in record["reason"]
    assert record["wall_seconds"] < 30
    assert "fake: after reading the IC, then nothing" in record["last_lines"]
    assert "hang" in out.stderr and "fake: after reading the IC" in out.stderr
    out = _run(["run", "sod.par", "--code", "swift", "--code-path", fake, "--set", "nSteps=5"], sod1d,
               FAKE_CRASH="7")
    assert out.returncode == external.EXIT_CODES["crash"]
    record = json.loads((sod1d / "sod.run.json").read_text())
    assert record["status"] == "crash" and record["exit_code"] == 7 and record["reason"] == "exit code 7"
    assert record["last_lines"][-1] == "fake: crashing at after reading the IC with exit code 7"
    out = _run(["run", "sod.par", "--code", "swift", "--code-path", fake_code(bins, "swift", "swift-3d", SWIFT_3D_53)],
               sod1d)
    assert out.returncode == external.EXIT_CODES["not_applicable"]
    assert "not_applicable: swift-3d is built for 3D (--with-hydro-dimension=3); the scene is 1D" in out.stderr


def test_budget_stops_a_run_that_keeps_writing(sod1d):
    fake = fake_code(sod1d / "bins", "swift", "swift-1d", SWIFT_1D)
    out = _run(["run", "sod.par", "--code", "swift", "--code-path", fake, "--budget", "2", "--set", "nSteps=100000",
                "--set", "iOutInterval=0"], sod1d)
    assert out.returncode == external.EXIT_CODES["hang"], out.stderr
    record = json.loads((sod1d / "sod.run.json").read_text())
    assert record["reason"] == "still running after its wall-clock budget of 2 s"
    assert 2 <= record["wall_seconds"] < 20


def test_an_output_name_with_a_folder_runs_the_code_in_that_folder(sod1d):
    fake = fake_code(sod1d / "bins", "swift", "swift-1d", SWIFT_1D)
    out = _run(["run", "sod.par", "-o", "runs/swift/sod", "--code", "swift", "--code-path", fake, "--threads", "1",
                "--set", "nSteps=10", "--set", "iOutInterval=10", "-q"], sod1d)
    assert out.returncode == 0, out.stderr
    folder = sod1d / "runs" / "swift"
    record = json.loads((folder / "sod.run.json").read_text())
    assert record["status"] == "ok" and record["snapshots"][-1]["step"] == 10
    assert (folder / "sod.yml").is_file() and (folder / "sod_0000.hdf5").is_file()
    assert not (sod1d / "sod.yml").exists() and not (sod1d / "sod.run.json").exists()
