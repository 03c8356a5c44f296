"""``sphtest ic``: the triple it writes, that it runs from its folder, and its errors."""
import json

import numpy as np
import pytest

from sphtest import cli
from sphtest.io import params, tipsy
from sphtest.io.scene import load_scene


def run_cli(args, capsys):
    """Run ``sphtest ARGS`` in-process; returns (exit code, stderr, stdout)."""
    with pytest.raises(SystemExit) as exit_info:
        cli.main(list(args))
    captured = capsys.readouterr()
    return exit_info.value.code, captured.err, captured.out


def test_ic_sod_ci_writes_a_triple_pkdgrav3_style(tmp_path, capsys):
    prefix = tmp_path / "runs" / "tube"
    code, err, _ = run_cli(["ic", "sod", "-q", "-o", str(prefix)], capsys)
    assert code == 0, err
    par = params.load(prefix.with_suffix(".par"), dialect="2023", require_infile=True)
    assert par["achInFile"] == "tube.tipsy" and par["achOutName"] == "tube"
    assert par["bStandard"] and par["nSteps"] * par["dDelta"] == pytest.approx(1.0)
    assert par["iSphDimension"] == 1 and par.is_sphtest_only()
    snap = tipsy.read(prefix.with_suffix(".tipsy"))
    assert snap.byteorder == "big" and snap.n_gas == 225 and snap.n_dark == 0 and snap.time == 0.0
    assert np.all(snap.gas["metals"] == 0) and np.all(snap.gas["phi"] == 0)
    scene = load_scene(prefix.with_suffix(".json"))
    assert scene["test"] == "sod" and scene["preset"] == "ci" and scene["n_particles"] == 225
    assert scene["left"]["n"] == 200 and scene["right"]["n"] == 25
    assert scene["valid_until"] >= par["nSteps"] * par["dDelta"]


@pytest.mark.parametrize("args", [["sod", "--preset", "ci"], ["sod", "--preset", "ladder-1d", "--resolution", "80"],
                                  ["sedov", "--preset", "ladder-1d", "--resolution", "100"]])
def test_ic_density_pass_uses_the_par_files_nsmooth(tmp_path, capsys, args):
    prefix = tmp_path / "t"
    code, err, _ = run_cli(["ic", *args, "-q", "-o", str(prefix)], capsys)
    assert code == 0, err
    scene = load_scene(prefix.with_suffix(".json"))
    assert scene["n_smooth"] == params.load(prefix.with_suffix(".par"))["nSmooth"]
    if args[0] == "sod":
        # A 1D lattice at the run's nSmooth (4: h = dx) has its side's exact density; at
        # the 5 the density pass took before, the file's rho was 0.6 % low on the left.
        gas = tipsy.read(prefix.with_suffix(".tipsy")).gas
        left = gas["rho"][(gas["x"] > -0.9 * scene["box"][0] / 2) & (gas["x"] < -0.1)]
        assert len(left) > 50 and np.max(np.abs(left / scene["left"]["rho"] - 1)) < 1e-5


def test_ic_then_run_from_its_folder(tmp_path, capsys, monkeypatch):
    code, err, _ = run_cli(["ic", "sod", "-q", "--resolution", "80", "-o", str(tmp_path / "s")], capsys)
    assert code == 0, err
    monkeypatch.chdir(tmp_path)
    code, err, _ = run_cli(["run", "s.par", "--quiet", "--threads", "2"], capsys)
    assert code == 0, err
    last = tipsy.read(tmp_path / "s.00100")
    first = tipsy.read(tmp_path / "s.tipsy")
    assert last.time == pytest.approx(1.0)
    # Mass is conserved and the tube has moved: the shock has heated the right side.
    assert last.gas["mass"].sum() == pytest.approx(first.gas["mass"].sum(), rel=1e-6)
    assert last.gas["temp"][last.gas["x"] > 0].max() > 8.5


def test_ic_ladder_writes_one_triple_per_rung(tmp_path, capsys):
    code, err, _ = run_cli(["ic", "sod", "-q", "--preset", "ladder-1d", "-o", str(tmp_path / "l")], capsys)
    assert code == 0, err
    for n in (80, 160, 320, 640, 1280):
        scene = json.loads((tmp_path / f"l-r{n}.json").read_text())
        assert scene["resolution"] == n and scene["left"]["n"] == n and scene["right"]["n"] == n // 8
        assert params.load(tmp_path / f"l-r{n}.par")["achInFile"] == f"l-r{n}.tipsy"


def test_ic_sedov_particle_1d(tmp_path, capsys):
    prefix = tmp_path / "b"
    code, err, _ = run_cli(["ic", "sedov", "-q", "--dim", "1", "--resolution", "100", "--inject", "particle",
                         "-o", str(prefix)], capsys)
    assert code == 0, err
    scene = load_scene(prefix.with_suffix(".json"))
    assert scene["inject"] == "particle" and scene["n_injected"] == 1 and scene["dim"] == 1
    gas = tipsy.read(prefix.with_suffix(".tipsy")).gas
    hot = gas["temp"] > 1e3
    assert gas["temp"][hot][0] == pytest.approx(scene["T_injected_K"], rel=1e-6)
    par = params.load(prefix.with_suffix(".par"))
    assert par["dConstGamma"] == pytest.approx(5 / 3) and par["dEtaCourant"] == 0.3


@pytest.mark.parametrize("args, message", [
    (["ic", "sedov", "--energy", "-1", "--dim", "1", "-o", "x"], "expected a positive"),
    (["ic", "sod", "--inject", "ball", "-o", "x"], "--inject is for sedov"),
    (["ic", "sod", "--preset", "nope", "-o", "x"], "expected one of thesis, ci"),
    (["ic", "sod", "--resolution", "100", "-o", "x"], "multiple of 8"),
    (["ic", "sedov", "--dim", "1", "--count", "500", "-o", "x"], "expected an integer from 1 to 200"),
    (["ic", "sod"], "no -o PREFIX"),
])
def test_ic_mistakes_are_one_line_errors(tmp_path, capsys, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    code, err, _ = run_cli(args, capsys)
    assert code == 2
    errors = [line for line in err.splitlines() if line.startswith("sphtest: error:")]
    assert len(errors) == 1 and message in errors[0] and "Traceback" not in err
    assert not any(p.suffix in (".tipsy", ".par", ".json") for p in tmp_path.iterdir())


def test_ic_list_shows_thesis_counts(capsys):
    code, _, out = run_cli(["ic", "sod", "--list"], capsys)
    assert code == 0
    lines = {line.split()[0]: line for line in out.splitlines()}
    assert "[256: 294912 particles]" in lines["thesis"]
    assert "[64: 1179648 particles]" in lines["cube"]
    code, _, out = run_cli(["ic", "sedov", "--list"], capsys)
    assert "[128: 2097152 particles]" in out
