"""The pkdgrav3 driver: sphtest-only names dropped or refused with the reason, the file pkdgrav3 reads,
its cost from .timing and stdout, and a fake pkdgrav3 (sphtest's engine behind pkdgrav3's formats) end to end."""
import json
import subprocess
import sys

import numpy as np
import pytest

from sphtest.codes import base, external, pkdgrav3
from sphtest.io import params, tipsy

from code_helpers import fake_code, lattice_sod
from conftest import sphtest_env


def _run_input(tmp_path, monkeypatch, dim=3, sets=()):
    monkeypatch.chdir(tmp_path)
    files = lattice_sod(tmp_path / "sim", dim, 16, 10, 5, cross=8)
    tokens = [t for item in sets for t in ("--set", item)]
    return external.load_run(files.par, tokens, 2)


@pytest.mark.parametrize("sets, reason", [
    ((), None),
    (("iSphDimension=3", "bSphRungLimiter=0", "bSphPkdgravSteps=1"), None),   # what pkdgrav3 does anyway
    (("bSphBalsara=1",), "bSphBalsara = True is sphtest-only and pkdgrav3's NewSPH has no Balsara switch"),
    (("dSphConductivity=0.5",), "dSphConductivity = 0.5 is sphtest-only and pkdgrav3's NewSPH has no artificial"),
    (("bSphAccelStep=0",), "bSphAccelStep = False is sphtest-only and pkdgrav3 (thesis commit"),
    (("dSphDensityTol=1e-6",), "dSphDensityTol = 1e-06 is sphtest-only and pkdgrav3's fBall iteration has a "
                               "built-in tolerance"),
])
def test_sphtest_only_names_are_dropped_or_refused(tmp_path, monkeypatch, sets, reason):
    run = _run_input(tmp_path, monkeypatch, sets=sets)
    why = pkdgrav3.DRIVER.refused(run)
    assert (why is None) if reason is None else why.startswith(reason)


def test_a_1d_scene_is_not_applicable(tmp_path, monkeypatch):
    run = _run_input(tmp_path, monkeypatch, dim=1)
    assert pkdgrav3.DRIVER.refused(run) == "pkdgrav3 is 3D only; the scene is 1D"


def test_the_written_file_is_pkdgrav3s_with_every_physics_setting(tmp_path, monkeypatch):
    run = _run_input(tmp_path, monkeypatch, sets=("iSphDimension=3", "nSteps=7", "dConstAlpha=0.75"))
    binary = base.Binary("pkdgrav3", "/opt/pkdgrav3", "test", "3.1.2", {"dialect": "2023"})
    plan = pkdgrav3.DRIVER.prepare(run, binary, tmp_path)
    written = params.load(tmp_path / "sim.pkdgrav3.par")
    assert not written.is_sphtest_only()
    assert plan.argv == ["/opt/pkdgrav3", "-sz", "2", "sim.pkdgrav3.par"]
    for name, value in run.explicit.items():
        if name not in params.SPHTEST_PARAMETERS:
            assert written[name] == value, name
    assert written["nSteps"] == 7 and written["dConstAlpha"] == 0.75
    hsmooth = tipsy.read(run.ic_path).gas["hsmooth"]
    assert written["dSoft"] == pytest.approx(float(hsmooth.min()) / 100)
    rows = {r.sphtest: r for r in plan.settings}
    assert rows["iSphDimension"].code == "(dropped)"
    assert rows["bSphRungLimiter"].unmapped and "no neighbour rung limiter" in rows["bSphRungLimiter"].note
    assert rows["(no dSoft)"].code == "dSoft"


def test_cost_from_timing_rows_and_the_active_counts_before_each_force_pass(tmp_path):
    (tmp_path / "a.timing").write_text("# Step Gravity IO Tree\n1 0.25 0.01 0.5\n2 0.125 0 0.125\n")
    (tmp_path / "a.out").write_text(
        "Doing Domain Decomposition (nActive = 100/100, iRung:0 iRungRT:0)\nCalculating Density without FastGas\n"
        "Calculating SPH forces, Step:0.000000 (rung 0)\n"
        "Skipping Domain Decomposition (nActive = 30/100, iRung:1 iRungDD:0)\n"
        "Calculating SPH forces, Step:0.500000 (rung 1)\n")
    cost = pkdgrav3.log_cost(tmp_path / "a.timing", tmp_path / "a.out")
    assert (cost.steps, cost.particle_updates, cost.seconds) == (2, 130, pytest.approx(1.01))


def _cli(argv, cwd, **env):
    return subprocess.run([sys.executable, "-m", "sphtest.cli", *map(str, argv)], cwd=cwd, capture_output=True,
                          text=True, env=sphtest_env(**env), timeout=300)


def test_fake_pkdgrav3_end_to_end_gives_the_builtin_engines_snapshots(tmp_path):
    lattice_sod(tmp_path / "sim", 3, 16, 6, 3, cross=8)
    fake = fake_code(tmp_path / "bins", "pkdgrav3")
    (tmp_path / "pk").mkdir()
    (tmp_path / "in").mkdir()
    for d in ("pk", "in"):
        for suffix in (".tipsy", ".par", ".json"):
            (tmp_path / d / f"sim{suffix}").write_bytes((tmp_path / f"sim{suffix}").read_bytes())
    out = _cli(["run", "sim.par", "--code", "pkdgrav3", "--code-path", fake, "--threads", "1"], tmp_path / "pk")
    assert out.returncode == 0, out.stderr
    record = json.loads((tmp_path / "pk" / "sim.run.json").read_text())
    assert record["status"] == "ok" and record["version"] == "3.1.2"
    assert [s["step"] for s in record["snapshots"]] == [3, 6]
    out = _cli(["run", "sim.par", "--threads", "1", "-q"], tmp_path / "in")
    assert out.returncode == 0, out.stderr
    for step in (3, 6):
        theirs, ours = (tipsy.read(tmp_path / d / f"sim.{step:05d}") for d in ("pk", "in"))
        for name in theirs.gas.dtype.names:  # the same engine on the same file: the same bits
            np.testing.assert_array_equal(theirs.gas[name], ours.gas[name], err_msg=name)
    updates = sum(json.loads(line)["particle_updates"] for line in
                  (tmp_path / "in" / "sim.steps.jsonl").read_text().splitlines())
    assert record["cost"]["particle_updates"] == updates + 1152   # + the start-up force pass
    assert record["cost"]["steps"] == 6


def test_fake_pkdgrav3_hang_in_its_density_pass_is_stopped_by_the_watch(tmp_path):
    lattice_sod(tmp_path / "sim", 3, 16, 6, 3, cross=8)
    fake = fake_code(tmp_path / "bins", "pkdgrav3")
    out = _cli(["run", "sim.par", "--code", "pkdgrav3", "--code-path", fake, "--stall", "3"], tmp_path,
               FAKE_HANG="1")
    assert out.returncode == external.EXIT_CODES["hang"]
    record = json.loads((tmp_path / "sim.run.json").read_text())
    assert record["status"] == "hang" and record["exit_code"] is None
    assert record["last_lines"][-1] == "fake: Calculating Density without FastGas, Step:0.000000 (rung 0), then nothing"
    assert [s["step"] for s in record["snapshots"]] == []     # only the .00000 start, not an output step


def test_softening_file_leaves_dsoft_unset_and_unknown_options_are_refused(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    files = lattice_sod(tmp_path / "sim", 3, 16, 10, 5, cross=8)
    run = external.load_run(files.par, [], 1, options={"softening": "file"})
    binary = base.Binary("pkdgrav3", "/opt/pkdgrav3", "test", "3.1.2", {"dialect": "2023"})
    pkdgrav3.DRIVER.prepare(run, binary, tmp_path)
    assert "dSoft" not in params.load(tmp_path / "sim.pkdgrav3.par").explicit()
    with pytest.raises(external.UserError, match="--code-option soften: not an option of the swift driver; "
                                                 "expected one of: none"):
        external.run_code(__import__("sphtest.codes.swift", fromlist=["DRIVER"]).DRIVER, files.par, [],
                          options={"soften": "x"})
