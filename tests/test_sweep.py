"""sphtest sweep: grid loading, a tiny real sweep end to end, resume after SIGKILL, failed points, Dask."""
import csv
import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest
from conftest import sphtest_env

from sphtest.workflows import sweep
from sphtest.errors import UserError

TINY = """
[sweep]
name = "tiny"

[base]
ic = {{ test = "sod", preset = "ladder-1d", resolution = 80 }}
set = {{ nSteps = 20, iOutInterval = 20 }}
check = false
compare = {{ plot = false }}

[grid]
nSmooth = {nsmooth}
"""

def _env():
    return sphtest_env()

def _sweep_file(tmp_path, nsmooth="[4, 6]", extra=""):
    path = tmp_path / "tiny.toml"
    path.write_text(TINY.format(nsmooth=nsmooth) + textwrap.dedent(extra))
    return path


def test_grid_is_the_cartesian_product_plus_listed_points(tmp_path):
    path = tmp_path / "g.toml"
    path.write_text(textwrap.dedent("""
        [base]
        ic = { test = "sod", preset = "ladder-1d", resolution = 80 }
        [grid]
        nSmooth = [4, 5, 6]
        iKernelType = [0, 1]
        "ic.resolution" = [80, 160]
        [[point]]
        dConstAlpha = 0.5
        """))
    s = sweep.load_sweep(path)
    assert len(s.points) == 3 * 2 * 2 + 1
    assert s.parameters == ["nSmooth", "iKernelType", "ic.resolution", "dConstAlpha"]
    p = s.points[5]
    assert p.overrides == {"nSmooth": 5, "iKernelType": 0, "ic.resolution": 160}
    assert p.table["set"] == {"nSmooth": 5, "iKernelType": 0} and p.table["ic"]["resolution"] == 160
    assert p.name == "nSmooth-5_iKernelType-0_ic.resolution-160"
    assert len({q.name for q in s.points}) == len(s.points)


def test_bad_grid_entries_are_one_line_errors(tmp_path):
    path = tmp_path / "b.toml"
    path.write_text('[base]\nic = { test = "sod" }\n[grid]\n"ic.resolutoin" = [1, 2]\n')
    with pytest.raises(UserError, match=r"b.toml: point 1 .*'ic.resolutoin': unknown ic option"):
        sweep.load_sweep(path)
    path.write_text('[base]\nic = { test = "sod" }\n[grid]\nnSmooth = 4\n')
    with pytest.raises(UserError, match=r"\[grid\].nSmooth: 4 is not a list"):
        sweep.load_sweep(path)


def _rows(out):
    with open(out / "results.csv", newline="") as fh:
        return {r["case"]: r for r in csv.DictReader(fh)}


@pytest.fixture(scope="module")
def tiny_sweep(tmp_path_factory):
    """Two good points and one the run refuses (iKernelType 9), two at once."""
    where = tmp_path_factory.mktemp("sweep")
    path = _sweep_file(where, extra="""
        [[point]]
        nSmooth = 5
        iKernelType = 9
        """)
    proc = subprocess.run([sys.executable, "-m", "sphtest.cli", "sweep", str(path), "-o", str(where / "out"),
                           "--jobs", "2", "--cache", str(where / "cache")], capture_output=True, text=True, env=_env(),
                          timeout=600)
    return where, proc


def test_tiny_sweep_table_has_parameters_metrics_and_costs(tiny_sweep):
    where, proc = tiny_sweep
    assert proc.returncode == 3, proc.stderr  # one point errored
    rows = _rows(where / "out")
    assert set(rows) == {"nSmooth-4", "nSmooth-6", "nSmooth-5_iKernelType-9"}
    for name, n in (("nSmooth-4", 4), ("nSmooth-6", 6)):
        row = rows[name]
        assert row["verdict"] == "pass" and int(row["nSmooth"]) == n
        assert 0 < float(row["L1_rho"]) < 0.2
        assert int(row["particle_steps"]) >= 20 * 90  # 90 particles, 20 base steps, >= 1 update each
        assert int(row["neighbour_interactions"]) > int(row["particle_steps"])
        assert float(row["cpu_seconds"]) > 0 and float(row["peak_rss_mb"]) > 20
    # more neighbours, more interactions per particle update
    per = {n: int(rows[n]["density_interactions"]) / int(rows[n]["particle_steps"]) for n in ("nSmooth-4", "nSmooth-6")}
    assert per["nSmooth-6"] > per["nSmooth-4"]


def test_failed_point_is_recorded_with_its_error(tiny_sweep):
    where, _ = tiny_sweep
    rec = json.loads((where / "out" / "nSmooth-5_iKernelType-9" / "point.json").read_text())
    assert rec["verdict"] == "error" and rec["error"].startswith("run: exit 2:") and "iKernelType" in rec["error"]
    assert _rows(where / "out")["nSmooth-5_iKernelType-9"]["iKernelType"] == "9"


def test_rerun_skips_finished_points(tiny_sweep):
    where, _ = tiny_sweep
    marker = where / "out" / "nSmooth-4" / "point.json"
    before = marker.stat().st_mtime_ns
    proc = subprocess.run([sys.executable, "-m", "sphtest.cli", "sweep", str(where / "tiny.toml"), "-o",
                           str(where / "out"), "--cache", str(where / "cache")], capture_output=True, text=True, env=_env(),
                          timeout=300)
    assert "3 finished earlier, 0 to run" in proc.stderr
    assert marker.stat().st_mtime_ns == before


def _sweep(path, out, *extra):
    return subprocess.run([sys.executable, "-m", "sphtest.cli", "sweep", str(path), "-o", str(out), "--jobs", "1",
                           "--cache", str(out.parent / "cache"), *extra], capture_output=True, text=True,
                          env=_env(), timeout=600)


def test_an_edited_base_runs_its_points_again(tmp_path):
    path = _sweep_file(tmp_path, nsmooth="[4]")
    out = tmp_path / "out"
    assert _sweep(path, out).returncode == 0
    first = json.loads((out / "nSmooth-4" / "point.json").read_text())
    again = _sweep(path, out)
    assert "1 finished earlier, 0 to run" in again.stderr
    path.write_text(path.read_text().replace("nSteps = 20, iOutInterval = 20", "nSteps = 24, iOutInterval = 24"))
    edited = _sweep(path, out)
    assert edited.returncode == 0, edited.stderr
    assert "0 finished earlier, 1 to run" in edited.stderr
    assert "1 finished with another configuration" in edited.stderr and "nSmooth-4" in edited.stderr
    second = json.loads((out / "nSmooth-4" / "point.json").read_text())
    assert second["configuration"] != first["configuration"]
    assert int(_rows(out)["nSmooth-4"]["steps"]) == 24 and int(first["cost"]["steps"]) == 20


def test_a_stage_past_its_time_limit_is_an_error_and_the_others_go_on(tmp_path):
    path = _sweep_file(tmp_path, nsmooth="[4]", extra="""
        [[point]]
        nSmooth = 5
        nSteps = 10000000
        iOutInterval = 10000000
        """)
    start = time.monotonic()
    proc = _sweep(path, tmp_path / "out", "--stage-timeout", "20")
    assert proc.returncode == 3, proc.stderr
    assert time.monotonic() - start < 300
    rows = _rows(tmp_path / "out")
    assert rows["nSmooth-4"]["verdict"] == "pass"
    stuck = json.loads((tmp_path / "out" / "nSmooth-5_nSteps-10000000_iOutInterval-10000000" / "point.json").read_text())
    assert stuck["verdict"] == "error" and "run: killed after the 20 s timeout" in stuck["error"]


def test_stage_timeout_in_the_file_is_checked(tmp_path):
    path = _sweep_file(tmp_path, nsmooth="[4]")
    path.write_text(path.read_text().replace('name = "tiny"', 'name = "tiny"\nstage_timeout = -1'))
    with pytest.raises(UserError, match=r"\[sweep\].stage_timeout: -1; expected seconds >= 0"):
        sweep.load_sweep(path)
    path.write_text(path.read_text().replace("stage_timeout = -1", "stage_timeout = 0"))
    assert sweep.load_sweep(path).stage_timeout == 0


def test_killed_sweep_resumes_without_redoing_finished_points(tmp_path):
    path = _sweep_file(tmp_path, nsmooth="[4, 5, 6]")
    out = tmp_path / "out"
    argv = [sys.executable, "-m", "sphtest.cli", "sweep", str(path), "-o", str(out), "--jobs", "1",
            "--cache", str(tmp_path / "cache"), "--quiet"]
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=_env())
    first = out / "nSmooth-4" / "point.json"
    deadline = time.time() + 240
    while not first.exists() and time.time() < deadline:
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert first.exists()
    assert not (out / "nSmooth-6" / "point.json").exists()
    stamps = {p: p.stat().st_mtime_ns for p in (out / "nSmooth-4").rglob("*") if p.is_file()}
    time.sleep(0.5)  # orphans of the killed sweep (none expected) would write within this
    done = subprocess.run(argv[:-1], capture_output=True, text=True, env=_env(), timeout=300)
    assert done.returncode == 0, done.stderr
    assert "1 finished earlier, 2 to run" in done.stderr
    assert {p: p.stat().st_mtime_ns for p in (out / "nSmooth-4").rglob("*") if p.is_file()} == stamps
    assert set(_rows(out)) == {"nSmooth-4", "nSmooth-5", "nSmooth-6"}
    assert all(r["verdict"] == "pass" for r in _rows(out).values())


def test_sweep_on_a_local_dask_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    path = _sweep_file(tmp_path, nsmooth="[4, 6]")
    s = sweep.load_sweep(path)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        records = sweep.run_sweep(s, tmp_path / "out", scheduler=cluster.scheduler_address,
                                  cache=tmp_path / "cache")
    assert [r["verdict"] for r in records] == ["pass", "pass"]
    assert [r["point"] for r in records] == ["nSmooth-4", "nSmooth-6"]
    assert all((tmp_path / "out" / r["point"] / "point.json").is_file() for r in records)
    assert float(_rows(tmp_path / "out")["nSmooth-6"]["L1_rho"]) > 0
