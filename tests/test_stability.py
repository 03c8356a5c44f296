"""The stability suite: each cheap case gives its expected verdicts with numbers far from the threshold;
the reports carry every record; a wrong expectation makes the exit code non-zero."""
from __future__ import annotations

import csv
import json
from dataclasses import replace

import pytest

from sphtest.workflows import stability, suite, suite_cases, suite_chain
from sphtest.workflows.stability_report import RECORD_KEYS
from sphtest.errors import UserError


@pytest.fixture(scope="module")
def glass_cache(tmp_path_factory):
    return tmp_path_factory.mktemp("glasses")


def run(name, tmp_path, cache=None):
    ctx = stability.Context(tmp_path, cache=cache, threads=2, quiet=True)
    return {r["variant"]: r for r in stability.run_case(stability.get_case(name), ctx)}


def test_contradiction_refused_before_any_step_naming_both(tmp_path):
    rec = run("contradiction", tmp_path)
    both, consistent = rec["both"], rec["consistent"]
    assert both["observed"] == "fails" and both["ok"]
    message = both["details"]["message"]
    assert "bGasOnTheFlyPrediction" in message and "bGasConsistentPrediction" in message
    assert message.startswith(str(tmp_path / "contradiction" / "both" / "both.par"))
    assert both["also"]["steps"] == 0
    assert consistent["observed"] == "passes" and consistent["also"]["steps"] == 1


def test_sod_without_viscosity_post_shock_noise_over_ten_times_the_viscous_run(tmp_path):
    rec = run("sod-no-viscosity", tmp_path)
    bare, viscous = rec["alpha-beta-0"], rec["viscosity"]
    assert bare["ok"] and viscous["ok"]
    assert bare["value"] > 3 * bare["threshold"]
    assert viscous["value"] < bare["threshold"]
    assert bare["value"] > 10 * viscous["value"]


def test_capped_rungs_trip_the_guard_while_free_rungs_conserve_energy(tmp_path):
    rec = run("max-rung", tmp_path)
    capped, free = rec["iMaxRung-1"], rec["rungs-free"]
    assert capped["observed"] == "fails" and capped["ok"]
    assert "more than half the box" in capped["details"]["fault"]
    assert capped["also"]["steps"] < 5
    assert free["observed"] == "passes" and free["also"]["steps"] == 5
    # The free run splits each base step (every particle on one substep would be 5).
    assert free["also"]["substeps"] >= 5 * 8
    assert free["also"]["energy_drift"] < 1e-3


def test_conductivity_shrinks_the_contact_pressure_blip(tmp_path):
    rec = run("contact-blip", tmp_path)
    without, with_ = rec["no-conductivity"], rec["conductivity"]
    assert without["ok"] and with_["ok"]
    assert with_["value"] < 0.5 * without["value"]
    # Conductivity must not cost the rest of the tube its accuracy.
    assert with_["also"]["L1_rho"] < 1.5 * without["also"]["L1_rho"]


def test_sedov_courant_only_loses_particles_across_the_box_and_eta_a_saves_it(tmp_path, monkeypatch):
    # A barely relaxed 16^3 glass (10 steps) keeps this in the default run; the failure is the time step's.
    monkeypatch.setitem(stability.GLASS_OPTIONS, 3, {**stability.GLASS_OPTIONS[3], "steps": 10})
    ctx = stability.Context(tmp_path, cache=tmp_path / "glasses", threads=2, quiet=True)
    records = stability.run_case(stability.get_case("sedov-accel"), ctx,
                                 variants=("pkdgrav3-courant-only", "pkdgrav3+accel"))
    bare, fixed = records
    assert bare["observed"] == "fails" and bare["ok"]
    assert bare["value"] >= 1 and bare["also"]["steps"] == 1
    # The one bad step also breaks the blast's shape and its energy.
    assert bare["also"]["energy_drift"] > 10
    assert bare["also"]["sphericity"] > 0.2
    assert fixed["observed"] == "passes" and fixed["ok"] and fixed["also"]["steps"] == 3
    assert fixed["also"]["energy_drift"] < 0.25
    assert fixed["also"]["sphericity"] < bare["also"]["sphericity"] / 2


@pytest.mark.slow
def test_sedov_every_variant_on_the_suite_glass(tmp_path, glass_cache):
    rec = run("sedov-accel", tmp_path, glass_cache)
    bare = rec["pkdgrav3-courant-only"]
    assert bare["observed"] == "fails" and bare["ok"] and bare["also"]["energy_drift"] > 10
    for name in ("pkdgrav3+accel", "pkdgrav3+limiter", "sphtest-courant-only"):
        good = rec[name]
        assert good["observed"] == "passes" and good["ok"], name
        assert good["also"]["steps"] == 3
        assert good["also"]["energy_drift"] < 0.25
        assert good["also"]["sphericity"] < bare["also"]["sphericity"] / 2


@pytest.mark.slow
def test_cubic_sod_box_unresolved_long_tube_resolved(tmp_path, glass_cache):
    rec = run("sod-cube", tmp_path, glass_cache)
    cube, tube = rec["cube-16"], rec["tube-64"]
    assert cube["ok"] and tube["ok"]
    assert cube["also"]["n_particles"] == tube["also"]["n_particles"] == 18432
    assert not cube["also"]["plateau_reached"] and tube["also"]["plateau_reached"]
    assert tube["value"] <= tube["threshold"]
    assert cube["also"]["h_right"] > 3 * tube["also"]["h_right"]


@pytest.mark.slow
def test_cubic_spline_pairs_at_nsmooth_150_wendland_c2_does_not(tmp_path):
    rec = run("pairing", tmp_path)
    spline, wendland = rec["cubic-spline"], rec["wendland-c2"]
    assert spline["ok"] and wendland["ok"]
    assert spline["value"] > 0.2
    assert wendland["value"] <= wendland["threshold"]
    assert spline["also"]["median_nn_over_spacing"] < 0.5 < wendland["also"]["median_nn_over_spacing"]


@pytest.mark.slow
def test_random_ic_noisier_and_worse_sod_than_glass(tmp_path, glass_cache):
    rec = run("random-ic", tmp_path, glass_cache)
    rand, glass = rec["random"], rec["glass"]
    assert rand["ok"] and glass["ok"]
    assert rand["value"] > 5 * glass["value"]
    assert rand["also"]["L1_rho"] > glass["also"]["L1_rho"]


def run_suite(out, cases):
    """The built-in stability suite, as `sphtest suite stability --case ...` runs it."""
    options = suite_chain.ChainOptions(cache=str(out.parent / "cache"), threads=1, quiet=True)
    return suite.run_suite(suite_cases.load_suite("stability"), out, options, only=cases)


def test_reports_hold_every_record_and_wrong_expectation_fails_the_suite(tmp_path, monkeypatch):
    out = tmp_path / "out"
    summary = run_suite(out, ["contradiction"])
    assert summary["verdict"] == "pass" and summary["kind"] == "stability"
    records = json.loads((out / "stability.json").read_text())
    assert records == json.loads(json.dumps(summary["cases"]))
    assert [r["variant"] for r in records] == ["both", "consistent"]
    for r in records:
        assert set(RECORD_KEYS) <= set(r)
        assert r["ok"] == (r["observed"] == r["expected"])
    rows = list(csv.DictReader((out / "stability.csv").open()))
    assert [row["observed"] for row in rows] == ["fails", "passes"]
    assert (out / "stability.png").read_bytes()[:4] == b"\x89PNG"
    page = (out / "index.html").read_text()
    assert 'src="stability.png"' in page and str(tmp_path) not in page.split("<body>")[1].split("contradiction/")[0]

    case = stability.get_case("contradiction")
    flipped = replace(case, variants=(replace(case.variants[0], expected="passes"),) + case.variants[1:])
    monkeypatch.setattr(stability, "CASES", tuple(flipped if c.name == case.name else c for c in stability.CASES))
    assert run_suite(tmp_path / "out2", ["contradiction"])["verdict"] == "fail"
    assert not json.loads((tmp_path / "out2" / "stability.json").read_text())[0]["ok"]


def test_unknown_case_is_one_line_error_listing_the_cases(tmp_path):
    with pytest.raises(UserError, match="--case sedov: not in suite 'stability'; expected one of sedov-accel.*"
                                        "contact-blip"):
        run_suite(tmp_path / "out", ["sedov"])
    path = tmp_path / "mine.toml"
    path.write_text('[suite]\nkind = "stability"\n[[case]]\nname = "sod-cubed"\n')
    with pytest.raises(UserError, match="mine.toml: \\[\\[case\\]\\] #1.name: 'sod-cubed' is not a stability case"):
        suite_cases.load_suite(str(path))
    path.write_text('[suite]\nkind = "stability"\n[[case]]\nname = "max-rung"\nset = { nSteps = 1 }\n')
    with pytest.raises(UserError, match="unknown key 'set'; expected only name"):
        suite_cases.load_suite(str(path))
    assert [c.name for c in suite_cases.load_suite("stability").cases] == list(stability.CASE_NAMES)


def test_suite_stability_cli_runs_one_case_and_writes_json(tmp_path):
    """`sphtest suite stability --case contradiction --json F`: the entry point users call."""
    import json
    import subprocess
    import sys

    out = tmp_path / "json.json"
    proc = subprocess.run([sys.executable, "-m", "sphtest.cli", "suite", "stability", "--case", "contradiction",
                           "-o", str(tmp_path / "res"), "--json", str(out), "-q"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    records = json.loads(out.read_text())
    assert {r["variant"] for r in records} and all(r["ok"] for r in records)
    assert all(r["case"] == "contradiction" for r in records)
    assert any(r["expected"] == "fails" and r["observed"] == "fails" for r in records)


def test_noh_wall_heating_without_conductivity_and_its_spread_with_it(tmp_path, glass_cache):
    """64^2 implosion to t = 0.6: the centre's entropy excess over the plateau against the threshold."""
    records = run("noh-wall-heating", tmp_path, glass_cache)
    bare, cond = records["no-conductivity"], records["conductivity"]
    assert bare["ok"] and cond["ok"]
    assert bare["value"] > 1.4 * bare["threshold"] and cond["value"] < 0.7 * cond["threshold"]
    assert bare["also"]["centre_rho_dip"] > cond["also"]["centre_rho_dip"] + 0.1
    assert (tmp_path / "noh-wall-heating" / "noh-wall-heating.png").read_bytes()[:4] == b"\x89PNG"
    assert cond["figures"][-1] == "noh-wall-heating/noh-wall-heating.png"


@pytest.mark.slow
def test_gresho_constant_viscosity_damps_the_vortex_balsara_keeps_it(tmp_path, glass_cache):
    records = run("gresho-viscosity", tmp_path, glass_cache)
    const, switch = records["alpha-1-constant"], records["balsara"]
    assert const["ok"] and switch["ok"]
    assert const["value"] > 1.3 * const["threshold"] and switch["value"] < 0.7 * switch["threshold"]
    assert const["also"]["L1_vphi_binned"] > 2 * switch["also"]["L1_vphi_binned"]


@pytest.mark.slow
def test_kh_constant_viscosity_stops_the_mode_balsara_lets_it_grow(tmp_path, glass_cache):
    """96^2 band to t = 1: ln(M / M_linear) against the threshold; the pair figure drawn."""
    records = run("kh-viscosity", tmp_path, glass_cache)
    const, switch, cond = records["alpha-1-constant"], records["balsara"], records["balsara+conductivity"]
    assert const["ok"] and switch["ok"] and cond["ok"]
    assert abs(const["value"]) > 1.3 * const["threshold"] and abs(switch["value"]) < 0.65 * switch["threshold"]
    # Measured: M = 0.0044 (decaying from the seed's 0.01) against 0.019 with the switch.
    assert switch["also"]["mode_amplitude"] > 3.0 * const["also"]["mode_amplitude"]
    assert const["also"]["mode_amplitude"] < 0.01 < switch["also"]["mode_amplitude"]
    assert (tmp_path / "kh-viscosity" / "kh-viscosity.png").read_bytes()[:4] == b"\x89PNG"
