"""The benchmark scenes at a tiny size, through the functions the benchmarks use.

Speed is never asserted: these keep the scenes, the measurement arithmetic and the
report working, and check the scenes are what the benchmarks say they are.
"""
from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import numpy as np
import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
sys.path.insert(0, str(BENCH))

import engine_throughput as et  # noqa: E402
import peers  # noqa: E402
import run_all  # noqa: E402
import scenes  # noqa: E402
from sphtest.engine import StepRecord  # noqa: E402

TINY = {
    "sod1d": lambda: scenes.sod_1d(80),
    # The benchmark's tube is 64 x 16 x 16 + 32 x 8 x 8; at nSmooth 48 the sparse
    # side needs 5+ particles across (16 x 4 x 4 + 8 x 2 x 2 cannot hold a kernel).
    "sod3d": lambda: scenes.sod_tube_3d(24, cross=12),
    "sedov3d": lambda: scenes.sedov_3d(8),
    "lattice": lambda: scenes.lattice(8, 32.0),
}


@pytest.fixture(scope="module", params=sorted(TINY))
def measured(request):
    scene = TINY[request.param]()
    return scene, et.measure(scene, threads=1, steps=1, repeats=2, warmup=1)


def test_sod1d_is_800_plus_100_of_equal_mass():
    s = scenes.sod_1d(800)
    x = s.pos[:, 0]
    assert s.n == 900 and np.count_nonzero(x < 0) == 800
    # Equal masses (float32, as the Tipsy IC holds them), mean density 1 over the unit tube.
    assert np.allclose(s.mass, s.mass[0]) and math.isclose(s.mass.sum(), 1.0, rel_tol=1e-6)


def test_sod3d_tube_is_18432_with_the_same_dense_spacing_along_every_axis():
    layout = scenes.sod.sod_layout(3, 64, "tube", 16)
    assert (layout.n_left, layout.n_right) == (16384, 2048)
    assert layout.box == (1.0, 0.125, 0.125)
    # After sod_combine's halving, dense spacing along x is 1/(2N); across it is box/(c/2)... per axis:
    spacing = [0.5 * b / n for b, n in zip(layout.left.box, layout.left.shape)]
    assert np.allclose(spacing, 1.0 / 128.0)


def test_tiny_tube_temperatures_follow_the_sod_states():
    s = TINY["sod3d"]()
    left = s.pos[:, 0] < 0
    P = (s.ic.scene["gamma"] - 1.0) * s.mass * s.u          # per particle: P V = (gamma-1) m u
    # Equal masses and the 8:1 number ratio: left P V over right P V = P_L/P_R / 8 = 10/8.
    ratio = P[left].mean() / P[~left].mean()
    assert ratio == pytest.approx(10.0 / 8.0, rel=0.05)


def test_sedov_energy_is_in_one_particle():
    s = TINY["sedov3d"]()
    hot = s.u > 100 * np.median(s.u)
    assert np.count_nonzero(hot) == 1
    units = scenes.Units.from_dict(s.ic.scene["units"])
    injected = float(s.mass[hot][0] * s.u[hot][0]) * units.energy_J
    assert injected == pytest.approx(scenes.sedov.ENERGY_J, rel=1e-6)


def test_measure_counts_positive_interactions_near_nsmooth(measured):
    scene, r = measured
    ns = scene.params["nSmooth"]
    assert r["n"] == scene.n and r["threads"] == 1
    assert r["interactions_per_s"]["median"] > 0 and r["updates_per_s"]["median"] > 0
    # Each active particle meets about nSmooth neighbours in each of its two loops.
    assert 0.5 * ns <= r["density_interactions_per_update"] <= 2.0 * ns
    assert 0.5 * ns <= r["force_interactions_per_update"] <= 2.0 * ns
    assert r["peak_rss_bytes"] > 0 and math.isfinite(r["us_per_update"]["median"])


def test_measured_run_keeps_fields_finite():
    scene = TINY["sod3d"]()
    eng = scene.engine(threads=1)
    recs = [eng.step(scene.dDelta) for _ in range(2)]
    state = eng.state()
    for name in ("pos", "vel", "rho", "u", "fball", "pressure"):
        assert np.all(np.isfinite(state[name])), name
    assert np.all(state["rho"] > 0)
    assert all(r.density_interactions > 0 and r.force_interactions > 0 for r in recs)
    # No net force on a closed periodic box: momentum stays ~0 (scale: total mass x sound speed).
    c = float(np.max(state["sound"]))
    assert np.max(np.abs(eng.momentum())) < 1e-8 * scene.mass.sum() * c


def _rec(wall, updates, dens, force, substeps=1):
    return StepRecord(step=1, time=0.0, dt_min=0.1, dt_max=0.1, substeps=substeps, rung_histogram=[updates],
                      density_interactions=dens, force_interactions=force, particle_updates=updates,
                      wall_seconds=wall)


def test_window_metrics_arithmetic():
    w = et.window_metrics([_rec(0.5, 1000, 30000, 32000), _rec(1.5, 3000, 90000, 96000, 2)], cpu_seconds=3.0)
    assert w["us_per_update"] == pytest.approx(2.0 / 4000 * 1e6)
    assert w["interactions_per_s"] == pytest.approx(248000 / 2.0)
    assert w["interactions_per_update"] == pytest.approx(62.0)
    assert w["seconds_per_step"] == pytest.approx(1.0) and w["substeps"] == 3
    assert w["cpu_us_per_update"] == pytest.approx(750.0) and w["cpu_per_wall"] == pytest.approx(1.5)


def test_spread_is_median_and_relative_range():
    s = et.spread([3.0, 1.0, 2.0])
    assert (s["median"], s["min"], s["max"]) == (2.0, 1.0, 3.0)
    assert s["spread"] == pytest.approx(1.0)


def _row(scene, threads, us, windows=None):
    return {"scene": scene, "threads": threads,
            "us_per_update": et.spread(windows) if windows else {"median": us}}


def test_goals_compute_speedup_flatness_and_verdicts():
    rows = [_row("sod3d-18432", 1, 4.0), _row("sod3d-18432", 2, 2.5), _row("sod1d-900", 1, 1.0),
            _row("lattice-16^3-ns32", 1, 5.0), _row("lattice-32^3-ns32", 1, 6.0),
            _row("lattice-64^3-ns32", 1, 7.0)]
    peer = {"scenes": [{"scene_kind": "sod3d", "ratio": 12.0}]}
    tube, speedup, vs_pysph, one_d, flat = run_all.evaluate_goals(rows, peer)
    assert tube["measured"] == 4.0 and tube["met"] is False  # the goal: 1.5
    assert speedup["measured"] == pytest.approx(1.6) and speedup["met"] is False
    assert vs_pysph["measured"] == 12.0 and vs_pysph["met"] is False
    assert one_d["measured"] == 1.0 and one_d["met"] is False
    assert flat["measured"] == pytest.approx(0.4) and flat["met"] is False
    assert "32^3 to 64^3: +17%" in flat["reference"]  # 7.0 / 6.0 - 1


def test_swift_and_memory_goals_from_the_peer_table_and_the_blast():
    table = {"meta": {"date": "2026-12-22"}, "rows": [
        {"scene": "sod-3d-ci", "code": "sphtest", "cpu_us_per_update": 2.6},
        {"scene": "sod-3d-ci", "code": "swift sphenix", "cpu_us_per_update": 7.6},
        {"scene": "sod-3d-ci", "code": "swift minimal", "cpu_us_per_update": 6.0},
        {"scene": "sod-1d", "code": "swift minimal", "cpu_us_per_update": 0.1}]}
    memory = {"engine_bytes_per_particle": 939.0, "peak_rss_bytes": 2.5 * 2**30, "steps": 2}
    *_, swift, blast = run_all.evaluate_goals([], None, memory=memory, code_table=table)
    assert swift["measured"] == pytest.approx(2.6 / 6.0) and swift["met"] is True  # the faster SWIFT scheme
    assert "swift minimal 6.00, swift sphenix 7.60" in swift["reference"]
    assert blast["measured"] == 939.0 and blast["met"] is False and "peak 2.50 GiB" in blast["reference"]
    assert run_all.swift_goal({})["measured"] is None  # no table: not measured, not failed


def _alt(scene, threads, n, per_round):
    return {"scene": scene, "threads": threads, "n": n, "per_round": per_round,
            "us_per_update": et.spread(per_round)}


def test_goals_take_ratios_within_alternated_rounds():
    # The host slows down between rounds: the separate medians give 1.6x and 40 %,
    # the ratios within each round 2.0x and 10 %.
    # The 1D tube's goal is the median of its many windows.
    rows = [_row("sod3d-18432", 1, 4.0), _row("sod3d-18432", 2, 2.5),
            _row("sod1d-900", 1, None, [0.7, 1.3, 0.6, 0.95, 0.8]),
            _row("lattice-16^3-ns32", 1, 5.0), _row("lattice-64^3-ns32", 1, 7.0)]
    alternated = [_alt("sod3d-18432", 1, 18432, [4.0, 6.0, 8.0]),
                  dict(_alt("sod3d-18432", 2, 18432, [2.0, 3.0, 4.0]), core_imbalance_per_round=[1.3, 1.05, 1.1]),
                  _alt("lattice-16^3-ns32", 1, 4096, [5.0, 7.0, 9.0]),
                  _alt("lattice-64^3-ns32", 1, 262144, [5.5, 7.7, 9.0])]
    pairs = [{"us_1thread": 4.0, "us_2threads": 2.1, "ratio": 4.0 / 2.1}, {"us_1thread": 5.0, "us_2threads": None},
             {"us_1thread": 6.0, "us_2threads": 3.0, "ratio": 2.0}]
    _, speedup, _, one_d, flat = run_all.evaluate_goals(rows, None, alternated, pairs)
    assert speedup["measured"] == pytest.approx(2.0) and speedup["met"] is True
    assert "separate processes 1.6" in speedup["reference"]
    # The pairs of processes are reported beside the goal (a failed pair left out), not taken for it.
    assert "2 pairs of processes back to back: median 1.95 (1.90, 2.00)" in speedup["reference"]
    # With the cores' speeds probed before each round, beside it.
    assert "the faster's before each round (`core_speeds`): median 1.10, max 1.30" in speedup["reference"]
    assert one_d["measured"] == pytest.approx(0.8) and one_d["met"] is True
    assert "median of 5 windows in one process (0.6-1.3)" in one_d["reference"]
    assert flat["measured"] == pytest.approx(0.1) and flat["met"] is True  # rounds 10 %, 10 %, 0 %
    assert "16^3 to 64^3" in flat["goal"]


def test_contention_rounds_make_their_own_goal():
    rows = [_row("sod3d-18432", 1, 4.0), _row("sod3d-18432", 2, 2.5)]
    quiet = [_alt("sod3d-18432", 1, 18432, [4.0, 4.0]), _alt("sod3d-18432", 2, 18432, [2.0, 2.1])]
    busy = [dict(_alt("sod3d-18432", t, 18432, per), busy_core=True, load_before=[1.2], wait_policy="x")
            for t, per in ((1, [4.4, 4.0, 5.0]), (2, [4.0, 3.2, 5.0]))]
    goals = run_all.evaluate_goals(rows, None, quiet + busy)
    speedup = next(g for g in goals if g["goal"] == "3D Sod tube, 2-thread speed-up")
    assert speedup["measured"] == pytest.approx((2.0 + 4.0 / 2.1) / 2)  # the quiet rounds only
    contention = next(g for g in goals if "busy core" in g["goal"])
    assert contention["measured"] == pytest.approx(1.1) and contention["met"] is True  # 1.1, 1.25, 1.0
    assert "median of 3 alternated rounds 1.10, 1.25, 1.00" in contention["reference"]


def test_busy_core_spins_on_one_core_until_the_block_ends():
    if len(os.sched_getaffinity(0)) < 2:
        pytest.skip("one core: no busy core beside the engine")
    import time

    def cpu_ticks(pid):
        stat = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return int(stat[11]) + int(stat[12])

    with et.busy_core() as pid:
        assert os.sched_getaffinity(pid) == {max(os.sched_getaffinity(0))}
        start = cpu_ticks(pid)
        deadline = time.monotonic() + 60  # a loaded machine gives it a core's share late
        while cpu_ticks(pid) <= start + 2 and time.monotonic() < deadline:
            time.sleep(0.1)
        assert cpu_ticks(pid) > start + 2  # it spins
    assert not Path(f"/proc/{pid}").exists()


def test_alternated_cases_keep_their_own_thread_counts():
    # Two engines in one process, stepped in turn: each runs with its own threads
    # (the OpenMP count is process-wide; CPU time cannot show it, since the idle
    # pool thread spins a while after the 2-thread case), each round a window of each.
    scene = TINY["sod3d"]()
    one, two = et.measure_alternated([(scene, 1), (scene, 2)], steps=1, rounds=2)
    assert len(one["per_round"]) == len(two["per_round"]) == 2
    assert one["threads_used"] == [1, 1] and two["threads_used"] == [2, 2]
    # The cores were probed before each round (None on a machine of one core).
    assert len(two["core_imbalance_per_round"]) == 2
    assert all(x is None or x >= 1.0 for x in two["core_imbalance_per_round"])
    assert one["interactions_per_update"]["median"] == pytest.approx(two["interactions_per_update"]["median"])
    # The phases split the engine's own step time, which lies within the wall time around
    # the binding's call: over all rounds they sum to at most the costliest round's cost.
    # How far under depends on the host (the call's own overhead took 12 % on a loaded
    # one), so the lower bound only catches a phase lost or a wrong unit.
    for row in (one, two):
        phases = row["phase_us_per_update"]
        assert set(phases) == {"cells", "marking", "density", "forces", "integrate"}
        assert phases["density"] > 0 and phases["forces"] > 0
        assert 0.5 * min(row["per_round"]) <= sum(phases.values()) <= max(row["per_round"])


def test_core_speeds_pins_each_core_in_turn_and_restores_the_mask():
    before = os.sched_getaffinity(0)
    speeds = et.core_speeds(repeats=1)
    assert os.sched_getaffinity(0) == before
    assert len(speeds) == len(before) and all(0 < s < 1.0 for s in speeds)
    assert et.core_imbalance([2.0, 1.0]) == 2.0 and et.core_imbalance([1.0]) is None


def test_markdown_has_a_row_per_case(measured):
    scene, r = measured
    result = {"machine": et.machine_info(), "quick": True, "repeats": 2, "engine": [r], "load_end": [0, 0, 0],
              "goals": run_all.evaluate_goals([r])}
    text = run_all.markdown(result)
    assert f"| {scene.name} | {scene.n} |" in text
    assert "## Goals" in text


def test_peers_skip_names_the_reason_when_pysph_is_missing(tmp_path, monkeypatch):
    status = peers.pysph_status(python=str(tmp_path / "no-venv" / "bin" / "python"))
    assert status["available"] is False and "no-venv" in status["reason"]
    monkeypatch.delenv(peers.PYTHON_VARIABLE, raising=False)
    status = peers.pysph_status()
    assert status["available"] is False and peers.PYTHON_VARIABLE in status["reason"]


def _peer_row(first_iterations):
    def code(us, updates, seconds, **extra):
        return {"steps": 10, "substeps": 20, "particle_updates": updates, "us_per_update": us,
                "us_per_particle_step": us, "step_seconds": seconds, "solve_seconds": seconds, "cpu_seconds": seconds,
                "metrics": {"L1_rho": 0.01}, "verdict": "pass", "failed": [], "preset": "sod-1d",
                "load_before": [0.5], **extra}
    pysph = code(30.0, 3000, 0.09, first_density_iterations=first_iterations, max_density_iterations=3,
                 density_iteration_cap=250, first_density_converged=first_iterations < 250)
    row = {"scene": "sod1d-900", "n": 900, "t_end": 1.0, "sphtest": code(1.0, 2000, 0.002), "pysph": pysph}
    if pysph["first_density_converged"]:
        row.update(ratio=30.0, wall_ratio=45.0, updates_ratio=1.5, cpu_ratio=44.0)
    return row


def test_peer_table_gives_time_to_solution_and_flags_an_unconverged_first_density():
    status = {"available": True, "version": "1.0b2"}
    text = peers.markdown({"pysph": status, "scenes": [_peer_row(1)]})
    assert "time to solution s" in text and "| 1, 3 (250) |" in text
    assert "| **PySPH / sphtest** | | 1.5x | **30x** | **45x** | 44x |" in text
    text = peers.markdown({"pysph": status, "scenes": [_peer_row(250)]})
    assert "**first not converged**" in text and "PySPH / sphtest" not in text


@pytest.mark.slow
def test_pysph_first_density_evaluation_converges(tmp_path):
    """PySPH's side of the peer benchmark on a small 1D tube: with h0 set, its first
    density evaluation converges in a few iterations (unset, it ran to its cap of 250)."""
    status = peers.pysph_status()
    if not status["available"]:
        pytest.skip(status["reason"])
    got = peers.run_pysph(scenes.sod_1d(80), 0.02, tmp_path, status["python"])
    assert "error" not in got, got.get("error")
    assert got["first_density_converged"] and got["first_density_iterations"] <= 5
    assert got["time"] == pytest.approx(0.02) and got["particle_updates"] == got["steps"] * 90


def test_peer_rows_name_the_failed_checks_and_their_preset():
    assert peers.checks_failed({"verdict": "pass", "failed": [], "preset": "sod-1d"}) == "none (sod-1d)"
    five = {"verdict": "fail", "failed": ["L1_rho", "L1_P", "L1_v", "L1_u", "v_noise"], "preset": "sod-3d"}
    assert peers.checks_failed(five) == "L1_rho, L1_P, L1_v +2 (sod-3d)"
    assert peers.checks_failed({"score_error": "no such time"}) == "no such time"


def test_sedov_thesis_benchmark_reports_time_memory_and_energy():
    """The 128^3 thesis blast's timer at 8^3: every figure it writes, the extrapolation labelled."""
    import sedov_thesis
    out = sedov_thesis.run(8, 3, 1, progress=None)
    assert out["n"] == 512 and out["steps"] == 3 and len(out["per_step"]) == 3
    assert out["particle_updates"] == sum(r["particle_updates"] for r in out["per_step"]) >= 3 * 512
    assert out["us_per_update"] == pytest.approx(1e6 * out["wall_seconds"] / out["particle_updates"])
    assert out["extrapolated_300_step_seconds"] == pytest.approx(out["wall_seconds"] * 100)
    assert set(out["phase_seconds"]) == {"cells", "marking", "density", "forces", "integrate"}
    assert out["engine_bytes_per_particle"] >= 0 and out["peak_rss_bytes"] > 0
    # The blast holds its energy (kinetic + thermal) to well under a percent over three steps.
    assert abs(out["energy_change"]) < 1e-2
    assert out["t_end"] == pytest.approx(3 * out["dDelta"])


def test_a_peer_table_with_no_run_keeps_the_last_one(tmp_path, monkeypatch):
    import code_peers
    results = tmp_path / "results"
    results.mkdir()
    (results / "code_peers.md").write_text("the last table\n")
    monkeypatch.setattr(code_peers, "RESULTS", results)
    work = tmp_path / "work"
    work.mkdir()
    (work / "meta.json").write_text('{"commit": "x", "cpu": "y", "load": "0", "date": "z"}\n')
    assert code_peers.main(["--work", str(work), "--table-only"]) == 1
    assert (results / "code_peers.md").read_text() == "the last table\n"
    assert not (results / "code_peers.json").exists()
