"""The PySPH driver: its Python found and probed, the IC handed over to float precision, the mapping,
and a fake PySPH Python (sphtest's engine behind the worker's protocol) end to end."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from sphtest.codes import base, external, pysph
from sphtest.io import tipsy
from sphtest.io.units import Units

from code_helpers import fake_code, lattice_sod
from conftest import sphtest_env


def test_kernel_factor_gives_nsmooth_neighbours():
    for dim, volume in ((1, 2.0), (2, math.pi), (3, 4 * math.pi / 3)):
        # sphtest's V_d fBall^d n = nSmooth with fBall = 2h and h = kernel_factor (m/rho)^(1/d)
        assert volume * (2 * pysph.kernel_factor(32, dim)) ** dim == pytest.approx(32)


def test_venv_folder_and_console_script_lead_to_the_python(tmp_path, monkeypatch):
    venv = tmp_path / "venv"
    (venv / "bin").mkdir(parents=True)
    script = venv / "bin" / "pysph"
    script.write_text(f"#!{venv / 'bin' / 'python'}\nimport sys\n")
    script.chmod(0o755)
    (venv / "bin" / "python").write_text("")
    assert pysph.DRIVER.expand(str(venv)) == [str(venv / "bin" / "python")]
    assert pysph.DRIVER.expand(str(script)) == [str(venv / "bin" / "python")]
    # a folder of binaries (not a venv): its pysph script stands for the script's Python, others for nothing
    assert pysph.DRIVER.expand(str(venv / "bin")) == [str(venv / "bin" / "python")]
    other = tmp_path / "bin"
    other.mkdir()
    (other / "swift").write_text("")
    (other / "swift").chmod(0o755)
    assert pysph.DRIVER.expand(str(other)) == []
    monkeypatch.setenv("PATH", str(venv / "bin"))
    monkeypatch.delenv("SPHTEST_PYSPH", raising=False)
    monkeypatch.setenv("SPHTEST_CODES_CONFIG", str(tmp_path / "none.toml"))
    assert pysph.DRIVER.locations() == [(str(venv / "bin" / "python"), "PATH")]


def test_prepare_hands_over_the_ic_to_float_precision(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    files = lattice_sod(tmp_path / "sim", 3, 16, 10, 5, cross=8)
    run = external.load_run(files.par, [], 2)
    binary = base.Binary("pysph", "/venv/bin/python", "test", "1.0b2", {})
    plan = pysph.DRIVER.prepare(run, binary, tmp_path)
    assert plan.argv == ["/venv/bin/python", "pysph_worker.py", "sim_pysph_in.npz", "sim"]
    assert (tmp_path / "pysph_worker.py").read_text() == pysph.WORKER.read_text()
    ic, data = tipsy.read(files.tipsy), np.load(tmp_path / "sim_pysph_in.npz")
    np.testing.assert_array_equal(data["pos"], ic.gas_pos())
    np.testing.assert_array_equal(data["h"], ic.gas["hsmooth"])     # PySPH's h = fBall/2
    units = Units.from_dict(run.scene["units"])
    np.testing.assert_allclose(units.T_from_u(data["u"], 1.4), ic.gas["temp"], rtol=1e-12)
    assert float(data["kernel_factor"]) == pytest.approx(pysph.kernel_factor(32, 3))
    assert str(data["kernel"]) == "CubicSpline" and float(data["cfl"]) == 0.4
    assert list(data["output_times"]) == [pytest.approx(0.05), pytest.approx(0.1)]
    unmapped = {r.sphtest for r in plan.settings if r.unmapped}
    assert {"dEta", "bSphRungLimiter", "bGasIsentropic"} <= unmapped


def test_fake_pysph_end_to_end(tmp_path):
    lattice_sod(tmp_path / "sim", 1, 200, 20, 10)
    fake = fake_code(tmp_path / "bins", "pysph", "python")
    out = subprocess.run([sys.executable, "-m", "sphtest.cli", "run", "sim.par", "--code", "pysph",
                          "--code-path", fake, "--threads", "1"], cwd=tmp_path, capture_output=True, text=True,
                         env=sphtest_env(), timeout=300)
    assert out.returncode == 0, out.stderr
    record = json.loads((tmp_path / "sim.run.json").read_text())
    assert record["status"] == "ok" and record["version"] == "1.0b2-fake"
    assert [s["file"] for s in record["snapshots"]] == ["sim.00010", "sim.00020"]
    last = tipsy.read(tmp_path / "sim.00020")
    assert last.time == pytest.approx(0.2) and last.n_gas == 225
    assert record["cost"]["particle_updates"] == record["cost"]["steps"] * 225
    cmp = subprocess.run([sys.executable, "-m", "sphtest.cli", "compare", "sim.00020", "--json", "-", "--quiet"],
                         cwd=tmp_path, capture_output=True, text=True, env=sphtest_env(), timeout=300)
    assert cmp.returncode in (0, 1), cmp.stderr
    rec = json.loads(cmp.stdout)[0]
    assert rec["code"] == "pysph" and rec["metrics"]["L1_rho"] < 0.05
