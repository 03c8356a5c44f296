"""`sphtest suite NAME --code X`: every case on another code, `not applicable` with the reason where the code
cannot run it, hangs and crashes recorded without stopping the suite, the results table naming the code."""
import csv
import json
import subprocess
import sys
import textwrap

import pytest

from sphtest import codes
from sphtest.workflows import suite_codes

from code_helpers import SWIFT_1D, fake_code, lattice_sod
from conftest import sphtest_env

pytest.importorskip("h5py", reason="h5py is the optional extra 'hdf5'")


@pytest.fixture
def small_suite(tmp_path):
    lattice_sod(tmp_path / "tube2d", 2, 32, 10, 5)
    path = tmp_path / "codes.toml"
    path.write_text(textwrap.dedent("""
        [suite]
        name = "codes"
        jobs = 1
        threads = 1

        [[case]]
        name = "glass-1d"
        relax = { shape = [64], box = [1], steps = 5 }
        bounds = { density_noise = 0.1 }

        [[case]]
        name = "sod-1d"
        ic = { test = "sod", preset = "ci" }
        set = { nSteps = 20, iOutInterval = 10 }
        compare = { plot = false }
        bounds = { L1_rho = 0.05, shock_pos_err = 3.0 }

        [[case]]
        name = "sod-2d"
        par = "tube2d.par"
        sidecar = "tube2d.json"
        compare = { plot = false }
        bounds = { L1_rho = 0.05 }
        """))
    fake_code(tmp_path / "bins", "swift", "swift-1d", SWIFT_1D)
    return path


def _suite(tmp_path, path, *args, **env):
    return subprocess.run([sys.executable, "-m", "sphtest.cli", "suite", str(path), "--code", "swift", "--code-path",
                           str(tmp_path / "bins"), "--cache", str(tmp_path / "cache"), "-q", *args],
                          cwd=tmp_path, capture_output=True, text=True, env=sphtest_env(**env), timeout=600)


def test_suite_on_a_code_with_verdicts_not_applicable_and_code_columns(tmp_path, small_suite):
    out = _suite(tmp_path, small_suite)
    assert out.returncode == 0, out.stdout + out.stderr
    summary = json.loads((tmp_path / "sphtest-results" / "codes-swift" / "summary.json").read_text())
    verdicts = {c["case"]: c["verdict"] for c in summary["cases"]}
    assert verdicts == {"glass-1d": "not applicable", "sod-1d": "pass", "sod-2d": "not applicable"}
    reasons = {c["case"]: c.get("reason") for c in summary["cases"]}
    assert reasons["sod-2d"] == "swift-1d is built for 1D (--with-hydro-dimension=1); the scene is 2D"
    assert "relaxes with sphtest's own engine" in reasons["glass-1d"]
    assert summary["code"] == "swift" and summary["verdict"] == "pass"
    rows = {r["case"]: r for r in csv.DictReader(open(tmp_path / "sphtest-results" / "codes-swift" / "results.csv"))}
    row = rows["sod-1d"]
    assert row["code"] == "swift" and row["code_version"].startswith("0.0-fake")
    assert "dimension=1" in row["code_build"] and "adiabatic_index=7/5" in row["code_build"]
    assert int(row["particle_steps"]) > 20 * 225 and float(row["seconds_per_update"]) > 0
    assert "not applicable" in out.stdout.lower()


def test_a_hang_is_recorded_with_the_last_lines_and_the_suite_goes_on(tmp_path, small_suite):
    out = _suite(tmp_path, small_suite, "--stall", "3", FAKE_HANG="1")
    assert out.returncode == 1, out.stdout + out.stderr                      # a hang fails the suite
    summary = json.loads((tmp_path / "sphtest-results" / "codes-swift" / "summary.json").read_text())
    sod = next(c for c in summary["cases"] if c["case"] == "sod-1d")
    assert sod["verdict"] == "hang" and "no new output, log line or snapshot for 3 s" in sod["reason"]
    assert "fake: after reading the IC, then nothing" in sod["last_lines"]
    assert {c["case"]: c["verdict"] for c in summary["cases"]}["sod-2d"] == "not applicable"
    page = (tmp_path / "sphtest-results" / "codes-swift" / "index.html").read_text()
    assert "hang: no new output, log line or snapshot for 3 s" in page
    assert "fake: after reading the IC, then nothing" in page


def test_budget_from_the_builtin_run_of_the_same_case(tmp_path):
    (tmp_path / "ref").mkdir()
    (tmp_path / "ref" / "summary.json").write_text(json.dumps({"cases": [
        {"case": "sod-3d", "cost": {"wall_seconds": 10.0}},
        {"case": "glass", "cost": {"wall_seconds": None}},
        {"case": "other-code", "code": {"name": "swift"}, "cost": {"wall_seconds": 3.0}}]}))
    ref = suite_codes.reference_seconds(tmp_path / "ref")
    assert ref == {"sod-3d": 10.0}

    class Options:
        code, budget, reference = "pkdgrav3", None, ref
    assert suite_codes.budget(Options, "sod-3d") == 10.0 * 5.0 * suite_codes.BUDGET_MARGIN
    assert suite_codes.budget(Options, "sod-1d") is None
    Options.budget = 42.0
    assert suite_codes.budget(Options, "sod-3d") == 42.0


def test_stability_budget_from_the_builtin_runs_longest_variant(tmp_path):
    """The built-in stability suite writes stability.json, not summary.json: a case's budget on
    another code comes from its longest variant that ran."""
    (tmp_path / "stability").mkdir()
    (tmp_path / "stability" / "stability.json").write_text(json.dumps([
        {"case": "sod-cube", "variant": "periodic", "observed": "passes", "seconds": 4.0},
        {"case": "sod-cube", "variant": "walls", "observed": "fails", "seconds": 30.0},
        {"case": "pairing", "variant": "cubic", "observed": "not applicable", "seconds": 99.0},
        {"case": "square", "variant": "a", "observed": "hang", "seconds": 7.0,
         "code": {"name": "swift"}}]))
    ref = suite_codes.reference_seconds(tmp_path / "stability")
    assert ref == {"sod-cube": 30.0}

    class Options:
        code, budget, reference = "swift", None, ref
    slowdown = codes.get("swift").DRIVER.slowdown
    assert suite_codes.budget(Options, "sod-cube") == 30.0 * slowdown * suite_codes.BUDGET_MARGIN
    assert suite_codes.reference_seconds(tmp_path / "nothing") == {}
    (tmp_path / "stability" / "stability.json").write_text("{not json")
    assert suite_codes.reference_seconds(tmp_path / "stability") == {}


def test_another_codes_run_shows_its_code_and_budget_not_step_records(tmp_path):
    import time

    from sphtest.workflows import suite_chain

    started = time.monotonic() - 390.4
    argv = ["run", "sim.par", "--quiet", "--code", "pkdgrav3", "--budget", "589", "--stall", "300"]
    assert suite_chain._stage_text("run", tmp_path, started, argv) == "run on pkdgrav3, 390 s of its 589 s budget"
    assert suite_chain._stage_text("run", tmp_path, started, argv[:5]) == "run on pkdgrav3, 390 s"
    (tmp_path / f"{suite_chain.IC_PREFIX}.steps.jsonl").write_text("{}\n{}\n")  # the built-in engine's records
    assert suite_chain._stage_text("run", tmp_path, started, ["run", "sim.par"]) == "run 2 steps, 390 s"
    assert suite_chain._stage_text("run", tmp_path, started, ["run", "--code", "builtin"]) == "run 2 steps, 390 s"
