"""`sphtest run`: parameter files on the engine, snapshots, log, restart, refusals."""
import json
import os
import shutil
import signal

import numpy as np
import pytest

from sphtest.io import params, tipsy
from sphtest.engine import runner
from sphtest.cli import main
from sphtest.errors import UserError

BASE = dict(bDoGas=1, bNewSPH=1, bDoGravity=0, bPeriodic=1, bGasBuiltinIdeal=1, dConstGamma=1.4,
            dConstAlpha=1.5, dConstBeta=3.0, dKpcUnit=0.02, dMsolUnit=1.96e4, bStandard=1)


def sod_1d(folder, nl=160, nr=20, n_steps=10, **extra):
    """A 1D Sod lattice (spacing ratio 8) and its parameter file."""
    x = np.r_[(np.arange(nl) + 0.5) / nl * 0.5 - 0.5, (np.arange(nr) + 0.5) / nr * 0.5]
    temp = np.r_[np.full(nl, 10.0), np.full(nr, 8.0)]
    tipsy.write(folder / "sod1d.tipsy", tipsy.gas_snapshot(0.0, np.full(nl + nr, 1.0 / (nl + nr)), x[:, None], temp=temp))
    values = dict(BASE, achInFile="sod1d.tipsy", achOutName="sod1d", nSteps=n_steps, dDelta=0.005,
                  iOutInterval=5, dxPeriod=1.0, nSmooth=5, iSphDimension=1)
    values.update(extra)
    params.write(folder / "sod1d.par", values)
    return folder / "sod1d.par"


def run_file(par, *tokens):
    settings = runner.settings_from(params.load(par, overrides=list(tokens) or None, require_infile=True))
    return runner.run(settings)


def test_run_writes_snapshots_log_and_records(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = run_file(sod_1d(tmp_path))
    assert [p.name for p in res.snapshots] == ["sod1d.00005", "sod1d.00010"]
    snap = tipsy.read("sod1d.00010")
    assert snap.byteorder == "big" and snap.n_gas == 180
    assert snap.time == pytest.approx(0.05, rel=1e-12)
    assert np.all(snap.gas["y"] == 0) and np.all(snap.gas["metals"] == 0)
    # Kept in input order: the dense side is still the first 160 particles.
    # (away from the second interface at x = +-1/2, which particles cross through the wrap)
    assert np.all(snap.gas["x"][20:150] < 0.1) and snap.gas["rho"][:160].mean() > 4 * snap.gas["rho"][160:].mean()
    lines = open("sod1d.log").read().splitlines()
    assert lines[0].startswith("# time z E T U Eth")
    rows = np.loadtxt("sod1d.log")
    assert rows.shape == (11, 14) and rows[-1, 0] == pytest.approx(0.05)
    records = [json.loads(line) for line in open("sod1d.steps.jsonl")]
    assert len(records) == 10 and records[-1]["particle_updates"] > 0
    p = np.array([r["momentum"] for r in records])
    scale = np.sum(snap.gas["mass"] * np.abs(snap.gas["vx"]))
    # Block time steps kick neighbours on different rungs at different times, so
    # momentum is conserved to the rung mismatch, not to round-off (see test_engine).
    assert np.max(np.abs(p)) < 1e-6 * scale


def test_log_columns_are_the_particle_sums_of_the_state_after_the_step():
    """pkdgrav3's L, F and W columns from the engine's chunked sums, as numpy sums them."""
    from sphtest.engine import Engine, EngineConfig

    rng = np.random.default_rng(3)
    n = 12 ** 3
    g = (np.indices((12, 12, 12)).reshape(3, -1).T + 0.5) / 12 - 0.5
    pos = g + rng.uniform(-0.02, 0.02, (n, 3))
    vel = rng.normal(0.0, 0.3, (n, 3))
    u = 1.0 + 0.5 * (pos[:, 0] > 0)
    eng = Engine(pos, vel, np.full(n, 1.0 / n), u, EngineConfig(dim=3, box=(1.0, 1.0, 1.0), n_smooth=32))
    rec = eng.step(0.002)
    raw = eng.raw
    m = raw.mass[:, None]
    want = np.r_[(m * np.cross(raw.pos, raw.vel)).sum(axis=0), (m * raw.acc).sum(axis=0),
                 np.sum(m[:, 0] * np.einsum("ij,ij->i", raw.pos, raw.acc))]
    assert np.abs(want[:3]).max() > 1e-6 and abs(want[6]) > 1e-6  # (F cancels to round-off: pair forces)
    for line in (runner.log_line(eng, rec.wall_seconds, rec), runner.log_line(eng, 0.0)):
        cols = np.array(line.split()[:13], dtype=float)
        assert cols[0] == eng.time and cols[2] == pytest.approx(eng.kinetic_energy(), rel=1e-10)
        scale = np.r_[np.full(3, np.abs(m * np.cross(raw.pos, raw.vel)).sum()), np.full(3, np.abs(m * raw.acc).sum()),
                      np.abs(m[:, 0] * np.einsum("ij,ij->i", raw.pos, raw.acc)).sum()]
        assert np.all(np.abs(cols[6:13] - want) <= 1e-10 * scale)


def test_n0_writes_density_pass_like_pkdgrav3(tmp_path, monkeypatch, thesis_dir):
    """The thesis's relaxation file, run with -n 0 on its own IC, as the thesis pipeline does."""
    monkeypatch.chdir(tmp_path)
    shutil.copy(thesis_dir / "sod_relax_cosmology_relax_sod_right.par", tmp_path)
    os.symlink(thesis_dir / "sod_ic_grid_isentrope_right.tipsy", tmp_path / "sod_ic_grid_isentrope_right.tipsy")
    res = run_file(tmp_path / "sod_relax_cosmology_relax_sod_right.par", "-n", "0")
    assert [p.name for p in res.snapshots] == ["relax_sod_right.00000"]
    out = tipsy.read("relax_sod_right.00000")
    assert out.byteorder == "little"  # bStandard = 0 in the thesis files
    g = out.gas
    ns = 4 / 3 * np.pi * (2 * g["hsmooth"].astype(float)) ** 3 * g["rho"] / g["mass"]
    assert abs(ns.mean() - 32) < 0.01 and ns.std() < 0.01
    ic = tipsy.read("sod_ic_grid_isentrope_right.tipsy").gas
    # The IC's temperatures go in and come out unchanged (T -> u -> T).
    assert np.allclose(g["temp"], ic["temp"], rtol=1e-6)
    assert np.allclose(g["rho"], ic["rho"], rtol=5e-3)  # the thesis IC carries pkdgrav3's own -n0 densities


def reference_and_twin(tmp_path, monkeypatch, **extra):
    """The tube run uninterrupted in a/; returns the same tube's parameter file in b/, the current folder."""
    for name in "ab":
        (tmp_path / name).mkdir()
    monkeypatch.chdir(tmp_path / "a")
    run_file(sod_1d(tmp_path / "a", **extra))
    monkeypatch.chdir(tmp_path / "b")
    return sod_1d(tmp_path / "b", **extra)


def test_restart_equals_uninterrupted_run(tmp_path, monkeypatch):
    par = reference_and_twin(tmp_path, monkeypatch, n_steps=12)
    settings = runner.settings_from(params.load(par, require_infile=True))

    class Interrupt:  # a step display on which SIGTERM arrives during step 6
        def start(self, total, initial=0):
            pass

        def set(self, step, **info):
            if step == 6:
                os.kill(os.getpid(), signal.SIGTERM)

    res = runner.run(settings, steps=Interrupt())
    assert res.exit_code == 143 and res.steps_done == 6
    assert os.path.exists("sod1d.chk.npz")
    res = runner.run(settings, restart=True)
    assert res.exit_code == 0
    a = (tmp_path / "a" / "sod1d.00012").read_bytes()
    b = (tmp_path / "b" / "sod1d.00012").read_bytes()
    assert a == b
    assert len(open("sod1d.steps.jsonl").read().splitlines()) == 12


def test_energy_conserved_over_100_steps_of_smooth_flow(tmp_path, monkeypatch):
    """A 1D sound wave with the default criteria: kinetic + thermal to 1e-3."""
    monkeypatch.chdir(tmp_path)
    n = 200
    x = (np.arange(n) + 0.5) / n - 0.5
    vel = np.zeros((n, 3))
    vel[:, 0] = 0.01 * np.sin(2 * np.pi * x)
    tipsy.write("wave.tipsy", tipsy.gas_snapshot(0.0, np.full(n, 1.0 / n), x[:, None], vel=vel, temp=np.full(n, 10.0)))
    params.write("wave.par", dict(BASE, achInFile="wave.tipsy", achOutName="wave", nSteps=100, dDelta=0.01,
                                  iOutInterval=0, nSmooth=5, iSphDimension=1))
    res = run_file(tmp_path / "wave.par")
    e = np.array([r.total for r in res.records])
    assert np.max(np.abs(e - e[0])) / e[0] < 1e-3
    p = np.array([r.momentum for r in res.records])
    assert np.max(np.abs(p - p[0])) < 1e-12


@pytest.mark.parametrize("change,message", [
    (dict(bDoGravity=1), "bDoGravity = 1 asks for gravity"),
    (dict(achInFile="missing.tipsy"), "missing.tipsy: no such file"),
    (dict(bPeriodic=0), "periodic boxes only"),
    (dict(dDelta=0.0), "expected a positive base step"),
])
def test_bad_run_settings_are_refused_in_one_line(tmp_path, monkeypatch, capsys, change, message):
    monkeypatch.chdir(tmp_path)
    par = sod_1d(tmp_path, **change)
    with pytest.raises(SystemExit) as exit_info:
        main(["run", str(par), "--quiet"])
    assert exit_info.value.code != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


def test_ic_with_nan_or_outside_box_is_refused(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    par = sod_1d(tmp_path)
    snap = tipsy.read("sod1d.tipsy")
    snap.gas["temp"][7] = np.nan
    tipsy.write("sod1d.tipsy", snap)
    with pytest.raises(UserError, match=r"sod1d.tipsy: gas particle 7: temp is nan"):
        run_file(par)
    snap.gas["temp"][7] = 10.0
    snap.gas["x"][3] = 0.75
    tipsy.write("sod1d.tipsy", snap)
    with pytest.raises(UserError, match=r"gas particle 3 at \[0.75\] lies outside the periodic box"):
        run_file(par)


def test_missing_infile_is_an_error_for_run(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    params.write("x.par", dict(BASE, nSteps=1, dDelta=0.1))
    with pytest.raises(UserError, match="achInFile"):
        params.load("x.par", require_infile=True)
