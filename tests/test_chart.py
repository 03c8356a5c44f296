"""sphtest chart: Pareto fronts, convergence orders and cheapest-within-bound on constructed tables."""
import csv
import subprocess
import sys

import numpy as np
import pytest
from conftest import sphtest_env

from sphtest.workflows import chart
from sphtest.errors import UserError

def _env():
    return sphtest_env()

def test_pareto_front_keeps_exactly_the_non_dominated_points():
    cost = [1.0, 2.0, 3.0, 4.0, 2.5, 5.0, 1.5]
    err = [0.9, 0.5, 0.45, 0.1, 0.6, 0.1, 0.95]
    # (2.5, 0.6) is beaten by (2, 0.5); (5, 0.1) by (4, 0.1); (1.5, 0.95) by (1, 0.9)
    assert list(chart.pareto_front(cost, err)) == [0, 1, 2, 3]


def test_pareto_front_against_brute_force_on_random_points():
    rng = np.random.default_rng(3)
    c, e = rng.random(200), rng.random(200)
    dominated = [(np.any((c <= c[i]) & (e <= e[i]) & ((c < c[i]) | (e < e[i])))) for i in range(200)]
    expected = sorted(np.flatnonzero(~np.array(dominated)), key=lambda i: c[i])
    assert list(chart.pareto_front(c, e)) == expected


def test_pareto_front_skips_nan_and_keeps_exact_duplicates():
    front = chart.pareto_front([1.0, 1.0, np.nan, 0.5], [0.2, 0.2, 0.01, np.nan])
    assert list(front) == [0, 1]


def test_fit_order_recovers_known_order_with_noise():
    rng = np.random.default_rng(0)
    n = np.array([50, 100, 200, 400, 800])
    err = 3.0 * n ** -1.5 * np.exp(rng.normal(0, 0.02, n.size))
    fit = chart.fit_order(n, err)
    assert fit.order == pytest.approx(1.5, abs=0.05)
    assert fit.prefactor == pytest.approx(3.0, rel=0.3)
    assert fit.r2 > 0.99


def test_fit_order_exact_power_law_and_refusal_of_one_resolution():
    fit = chart.fit_order([10, 20, 40], [1.0, 0.25, 0.0625])
    assert fit.order == pytest.approx(2.0, abs=1e-12)
    with pytest.raises(UserError):
        chart.fit_order([10, 10], [0.1, 0.2])


def _write_table(path, rows):
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def _synthetic_rows():
    """Two kernels at four resolutions: kernel 0 converges at order 1, kernel 2 at order 2 (but costs 3x)."""
    rows = []
    for kernel, order, price in ((0, 1.0, 1.0), (2, 2.0, 3.0)):
        for n in (50, 100, 200, 400):
            rows.append({"point": f"k{kernel}-n{n}", "verdict": "pass", "iKernelType": kernel, "ic.resolution": n,
                         "dim": 1, "L1_rho": 2.0 * n ** -order, "cpu_seconds": price * n / 100.0})
    return rows


def test_chart_on_constructed_table(tmp_path):
    rows = _synthetic_rows()
    _write_table(tmp_path / "results.csv", rows)
    report = chart.make_chart(tmp_path, tmp_path / "chart", metric="L1_rho", cost="cpu_seconds", bounds=[1e-3])
    orders = {o["group"]: o["order"] for o in report["orders"]}
    assert orders["kernel=0"] == pytest.approx(1.0, abs=1e-9)
    assert orders["kernel=2"] == pytest.approx(2.0, abs=1e-9)
    # brute-force front on the same rows
    c = np.array([r["cpu_seconds"] for r in rows])
    e = np.array([r["L1_rho"] for r in rows])
    on_front = {rows[i]["point"] for i in range(len(rows))
                if not np.any((c <= c[i]) & (e <= e[i]) & ((c < c[i]) | (e < e[i])))}
    assert {p["config"] for p in report["pareto"]} == {chart.label(r, ["iKernelType", "ic.resolution"])
                                                       for r in rows if r["point"] in on_front}
    # error <= 1e-3: kernel 0 needs N >= 2000 (not in the table); kernel 2 meets it from N = 50 (2/2500 = 8e-4)
    best = report["cheapest"][0]
    assert best["config"] == "kernel=2 N=50" and best["meeting"] == 4
    for name in ("pareto.png", "convergence.png", "index.html"):
        assert (tmp_path / "chart" / name).stat().st_size > 1000
    assert "kernel=2 N=50" in (tmp_path / "chart" / "cheapest.csv").read_text()
    html = (tmp_path / "chart" / "index.html").read_text()
    assert 'src="pareto.png"' in html and "http" not in html


def test_chart_costs_engine_seconds_by_default_else_wall_seconds(tmp_path):
    # cpu_seconds would put kernel 2 (3x the engine time) on the cheap side: a start-up
    # dominated process time; the default must chart the engine's own seconds.
    rows = [dict(r, engine_seconds=r["cpu_seconds"], cpu_seconds=5.0 - r["cpu_seconds"] / 10.0,
                 wall_seconds=r["cpu_seconds"] * 1.1) for r in _synthetic_rows()]
    _write_table(tmp_path / "results.csv", rows)
    report = chart.make_chart(tmp_path, tmp_path / "chart", metric="L1_rho")
    assert report["cost"] == "engine_seconds"
    assert report["pareto"][0]["config"] == "kernel=0 N=50" and "engine_seconds" in report["pareto"][0]
    for r in rows:
        r["engine_seconds"] = ""          # another code: no step records
    _write_table(tmp_path / "results.csv", rows)
    assert chart.make_chart(tmp_path, tmp_path / "chart", metric="L1_rho")["cost"] == "wall_seconds"


def test_a_front_per_scene_and_labels_without_unset_parameters(tmp_path):
    # The 3D tube costs more and errs more than the 1D one: on one front it would vanish,
    # but it is no alternative to a 1D run; each scene has its own front.
    rows = [{"case": "tube-1d", "test": "sod", "dim": 1, "ic.preset": "ci", "relax.shape": "", "L1_rho": 0.01,
             "engine_seconds": 1.0},
            {"case": "tube-1d-fine", "test": "sod", "dim": 1, "ic.preset": "ci", "relax.shape": "", "L1_rho": 0.02,
             "engine_seconds": 2.0},
            {"case": "tube-3d", "test": "sod", "dim": 3, "ic.preset": "ci-3d", "relax.shape": "", "L1_rho": 0.03,
             "engine_seconds": 10.0}]
    _write_table(tmp_path / "results.csv", rows)
    report = chart.make_chart(tmp_path, tmp_path / "chart", metric="L1_rho")
    assert {(p["scene"], p["config"]) for p in report["pareto"]} == {("sod 1D", "preset=ci"), ("sod 3D", "preset=ci-3d")}
    (tmp_path / "results.json").write_text('{"suite": "s", "columns": {}}')  # a suite's table: cases by name
    report = chart.make_chart(tmp_path, tmp_path / "chart", metric="L1_rho")
    assert {p["config"] for p in report["pareto"]} == {"tube-1d", "tube-3d"}
    assert chart.label({"a": None, "b": 2}, ["a", "b"]) == "b=2"


def test_chart_cli_unknown_metric_is_one_line(tmp_path):
    _write_table(tmp_path / "results.csv", _synthetic_rows())
    proc = subprocess.run([sys.executable, "-m", "sphtest.cli", "chart", str(tmp_path), "--metric", "L9"],
                          capture_output=True, text=True, env=_env())
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "no column 'L9'" in proc.stderr
