"""The gasoline-style .param beside every IC, glass and run: pynbody reads sphtest's units from it."""
import os

import numpy as np
import pytest

from sphtest import cli
from sphtest.io import gasoline
from sphtest.io.scene import load_scene
from sphtest.io.units import Units

pynbody = pytest.importorskip("pynbody", reason="pynbody not installed; it is the reader these files are for")


def run_cli(args, capsys):
    with pytest.raises(SystemExit) as stop:
        cli.main([str(a) for a in args])
    out, err = capsys.readouterr()
    return stop.value.code, err


def _left_density_kgm3(path):
    sim = pynbody.load(str(path))
    gas = sim.gas
    left = np.asarray(gas["x"].in_units(gas["x"].units)) < -0.1 * float(gas["x"].max())
    return float(np.median(gas["rho"].in_units("kg m^-3")[left])), sim


def test_param_text_is_what_pynbody_parses():
    text = gasoline.param_text(Units(0.02, 1.96e4), gamma=1.4, mean_molecular_weight=1.0, what="x.tipsy")
    values = dict(line.split(" = ") for line in text.splitlines() if not line.startswith("#"))
    assert values == {"dKpcUnit": "0.02", "dMsolUnit": "19600.0", "bComove": "0", "dConstGamma": "1.4",
                      "dMeanMolWeight": "1.0"}  # no bDoublePos: pynbody reads "0" as true
    assert gasoline.write_param("x", Units.dimensionless(), gamma=1.4) is None


def test_pynbody_gets_the_ics_density_in_physical_units(tmp_path, capsys):
    prefix = tmp_path / "sod"
    code, err = run_cli(["ic", "sod", "--preset", "ci", "-q", "-o", prefix], capsys)
    assert code == 0, err
    assert (tmp_path / "sod.param").is_file()
    scene = load_scene(prefix.with_suffix(".json"))
    rho, sim = _left_density_kgm3(prefix.with_suffix(".tipsy"))
    # pynbody's Msol and kpc differ from pkdgrav3's rounder constants by < 0.1 %
    assert rho == pytest.approx(scene["left"]["rho_kgm3"], rel=2e-3)
    assert float(sim.gas["temp"].max()) == pytest.approx(10.0, rel=1e-6)  # K, as written
    box_kpc = float(sim.gas["x"].in_units("kpc").max() - sim.gas["x"].in_units("kpc").min())
    assert box_kpc == pytest.approx(0.02 * scene["box"][0], rel=0.02)
    # Without the .param pynbody assumes 1 kpc and 1e10 Msol: the density 4x off.
    os.unlink(tmp_path / "sod.param")
    with pytest.warns(RuntimeWarning, match="param file"):
        wrong, _ = _left_density_kgm3(prefix.with_suffix(".tipsy"))
    assert wrong / scene["left"]["rho_kgm3"] == pytest.approx(1e10 / (1.96e4 / 0.02 ** 3), rel=2e-3)


def test_a_runs_snapshots_get_their_own_param(tmp_path, capsys, monkeypatch):
    code, err = run_cli(["ic", "sod", "--preset", "ci", "--resolution", "80", "-q", "-o", tmp_path / "s"], capsys)
    assert code == 0, err
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.param").unlink()
    code, err = run_cli(["run", "s.par", "-q", "--threads", "1", "-n", "4", "-o", "out/t"], capsys)
    assert code == 0, err
    assert (tmp_path / "out" / "t.param").is_file() and not (tmp_path / "s.param").exists()
    scene = load_scene(tmp_path / "s.json")
    rho, _ = _left_density_kgm3(tmp_path / "out" / "t.00004")
    assert rho == pytest.approx(scene["left"]["rho_kgm3"], rel=0.01)  # 4 steps: the left state untouched


def test_relax_writes_a_param_beside_the_glass(tmp_path, capsys):
    out = tmp_path / "g.tipsy"
    code, err = run_cli(["relax", "--shape", "16,16", "--box", "1,1", "--steps", "5", "-q", "-o", out], capsys)
    assert code == 0, err
    sim = pynbody.load(str(out))
    assert float(sim.gas["mass"].in_units("Msol").sum()) == pytest.approx(1.96e4, rel=2e-3)  # density 1, box 1
