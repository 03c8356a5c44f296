"""The drivers on the real codes, where their binaries are found (SPHTEST_SWIFT, SPHTEST_PKDGRAV3,
SPHTEST_PYSPH, the config file or PATH); skipped with the reason elsewhere."""
import json
import subprocess
import sys

import numpy as np
import pytest

from sphtest import codes
from sphtest.errors import UserError
from sphtest.io import scene as scenes, snapshots, tipsy

from code_helpers import lattice_sod
from conftest import sphtest_env

pytestmark = pytest.mark.external


def _binaries(name):
    try:
        found = [b for b in codes.get(name).DRIVER.find() if b.problem is None]
    except UserError as err:  # a broken config file is a reason to skip, said so
        pytest.skip(f"{name}: {err}")
    if not found:
        pytest.skip(f"no usable {name} binary (set SPHTEST_{name.upper()} or put it on PATH)")
    return found


def _cli(argv, cwd, timeout=900):
    return subprocess.run([sys.executable, "-m", "sphtest.cli", *map(str, argv)], cwd=cwd, capture_output=True,
                          text=True, env=sphtest_env(), timeout=timeout)


def _sod1d(tmp_path):
    out = _cli(["ic", "sod", "--preset", "ci", "-o", "sod", "--quiet"], tmp_path)
    assert out.returncode == 0, out.stderr


def test_swift_keeps_the_ic_and_passes_the_1d_sod_tube(tmp_path):
    pytest.importorskip("h5py")
    found = [b for b in _binaries("swift") if b.build["dimension"] == 1 and b.build["adiabatic_index"] == "7/5"]
    if not found:
        pytest.skip("no SWIFT binary configured --with-hydro-dimension=1 --with-adiabatic-index=7/5")
    _sod1d(tmp_path)
    out = _cli(["run", "sod.par", "--code", "swift", "--code-path", found[0].path, "--threads", "1",
                "--set", "nSteps=60", "--set", "iOutInterval=30"], tmp_path)
    assert out.returncode == 0, out.stderr
    record = json.loads((tmp_path / "sod.run.json").read_text())
    assert [s["step"] for s in record["snapshots"]] == [30, 60]
    assert record["cost"]["particle_updates"] > 60 * 225
    cmp = _cli(["compare", "sod_0001.hdf5", "--ic", "sod.json", "--json", "-", "--quiet"], tmp_path)
    rec = json.loads(cmp.stdout)[0]
    assert rec["code"] == "swift" and rec["verdict"] == "pass", rec["failures"]
    # SWIFT's particles are sphtest's: the same masses to float precision, in the IC's order by ID.
    scene = scenes.load_scene(tmp_path / "sod.json")
    first, ic = snapshots.read(tmp_path / "sod_0000.hdf5", scene), tipsy.read(tmp_path / "sod.tipsy")
    assert first.time == pytest.approx(0.3)
    np.testing.assert_array_equal(first.gas["mass"], ic.gas["mass"])
    moved = (first.gas_pos()[:, 0] - ic.gas_pos()[:, 0] + 0.5) % 1.0 - 0.5        # periodic, minimum image
    assert np.all(np.abs(moved) < 0.3 * 0.2)                                      # less than v t
    # One output at the end only: SWIFT needs one before it (step 1), and the run ends with both.
    out = _cli(["run", "sod.par", "--code", "swift", "--code-path", found[0].path, "--threads", "1",
                "--set", "nSteps=3", "--set", "iOutInterval=0"], tmp_path)
    assert out.returncode == 0, out.stderr
    record = json.loads((tmp_path / "sod.run.json").read_text())
    assert [s["step"] for s in record["snapshots"]] == [1, 3]


def test_pkdgrav3_reads_the_ic_and_agrees_with_the_builtin_density(tmp_path):
    found = _binaries("pkdgrav3")
    for folder in ("pk", "in"):
        (tmp_path / folder).mkdir()
        lattice_sod(tmp_path / folder / "sim", 3, 16, 2, 1, cross=8)
    sets = ["--set", "bSphPkdgravSteps=1", "--set", "bSphRungLimiter=0", "--threads", "1"]
    out = _cli(["run", "sim.par", "--code", "pkdgrav3", "--code-path", found[0].path, *sets], tmp_path / "pk")
    assert out.returncode == 0, out.stderr
    assert _cli(["run", "sim.par", *sets, "-q"], tmp_path / "in").returncode == 0
    start, ic = tipsy.read(tmp_path / "pk" / "sim.00000"), tipsy.read(tmp_path / "pk" / "sim.tipsy")
    np.testing.assert_array_equal(start.gas_pos(), ic.gas_pos())      # pkdgrav3's copy of the IC
    theirs, ours = (tipsy.read(tmp_path / d / "sim.00001").gas["rho"].astype(float) for d in ("pk", "in"))
    assert np.median(np.abs(theirs / ours - 1)) < 1e-4


def test_pysph_runs_the_1d_sod_tube(tmp_path):
    found = _binaries("pysph")
    _sod1d(tmp_path)
    out = _cli(["run", "sod.par", "--code", "pysph", "--code-path", found[0].path, "--threads", "1",
                "--set", "nSteps=30", "--set", "iOutInterval=30"], tmp_path, timeout=3600)
    assert out.returncode == 0, out.stderr
    record = json.loads((tmp_path / "sod.run.json").read_text())
    assert record["status"] == "ok" and [s["step"] for s in record["snapshots"]] == [30]
    cmp = _cli(["compare", "sod.00030", "--ic", "sod.json", "--json", "-", "--quiet"], tmp_path)
    assert json.loads(cmp.stdout)[0]["metrics"]["L1_rho"] < 0.02


def test_swift_runs_the_stability_contact_blip_and_its_max_rung_guard_is_a_crash(tmp_path):
    pytest.importorskip("h5py")
    found = [b for b in _binaries("swift") if b.build["dimension"] == 1 and b.build["adiabatic_index"] == "7/5"]
    if not found:
        pytest.skip("no SWIFT binary configured --with-hydro-dimension=1 --with-adiabatic-index=7/5")
    out = _cli(["suite", "stability", "--code", "swift", "--code-path", found[0].path, "--threads", "1", "-q",
                "--case", "contact-blip", "--case", "max-rung"], tmp_path, timeout=1800)
    records = {(r["case"], r["variant"]): r for r in json.loads(
        (tmp_path / "sphtest-results" / "stability-swift" / "stability.json").read_text())}
    blip = records[("contact-blip", "no-conductivity")]
    assert blip["observed"] in ("fails", "passes") and 0 < blip["value"] < 1, out.stdout + out.stderr
    assert blip["code"]["name"] == "swift" and blip["code"]["build"]["dimension"] == 1
    # A base step of 0.1 with the rungs capped at 1: SWIFT refuses the step below its dt_min.
    capped = records[("max-rung", "iMaxRung-1")]
    assert capped["observed"] == "crash" and any("dt_min" in line for line in capped["last_lines"])
    assert records[("max-rung", "rungs-free")]["observed"] == "passes"
    assert out.returncode == 1                               # the crash fails the suite
