"""The built-in engine through the driver interface of sphtest.codes."""
import os
import subprocess

import pytest
from conftest import sphtest_env

from sphtest import codes
from sphtest.errors import UserError
from sphtest.problems import common
from sphtest.problems.sod import ic as sod


@pytest.fixture(scope="module")
def sod_prefix(tmp_path_factory):
    where = tmp_path_factory.mktemp("ic")
    common.write_ic(where / "tube", sod.make_sod(1, 80))
    return where / "tube"


def test_a_run_folder_from_an_ic_runs_by_command_and_in_process_alike(sod_prefix, tmp_path):
    driver = codes.get("sphtest")
    assert driver.describe()["code"] == "sphtest" and codes.names()[0] == "sphtest"
    assert codes.get("builtin") is driver
    parfile = driver.prepare(sod_prefix, tmp_path / "a", {"nSteps": 3, "iOutInterval": 2})
    assert parfile == tmp_path / "a" / "tube.par" and (tmp_path / "a" / "tube.tipsy").is_file()
    done = subprocess.run(driver.command(parfile.name, threads=1), cwd=parfile.parent, env=sphtest_env(),
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    snaps = driver.snapshots(parfile.parent, "tube")
    assert sorted(snaps) == [2, 3]
    last = driver.read_snapshot(snaps[3])
    assert last.n_gas == 90 and last.time == pytest.approx(3 * sod.DELTA)
    cost = driver.cost(parfile.parent, "tube")
    assert cost["steps"] == 3 and cost["particle_steps"] >= 3 * 90 and cost["engine_seconds"] > 0
    # The same parameter file run in this process writes the same bytes.
    other = driver.prepare(sod_prefix, tmp_path / "b", {"nSteps": 3, "iOutInterval": 2})
    cwd = os.getcwd()
    os.chdir(other.parent)
    try:
        result = driver.run(driver.settings(other.name, threads=1))
    finally:
        os.chdir(cwd)
    assert result.steps_done == 3
    assert (other.parent / "tube.00003").read_bytes() == snaps[3].read_bytes()


def test_an_unknown_code_is_one_line():
    with pytest.raises(UserError, match="--code gasoline: unknown code; expected one of sphtest, pkdgrav3, swift"):
        codes.get("gasoline")
