"""sphtest suite: TOML loading, stage measurement, recipe cache, and the smoke suite's verdict."""
import json
import subprocess
import sys
import textwrap
import time

import pytest
from conftest import sphtest_env

from sphtest.workflows import suite, suite_cases, suite_chain, suite_figures, suite_report, suite_stages
from sphtest.errors import UserError

def _env():
    return sphtest_env()

def _write(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def test_builtin_suites_load_with_bounds_on_every_case():
    names = suite_cases.builtin_suites()
    assert {"smoke", "thesis", "convergence"} <= set(names)
    smoke = suite_cases.load_suite("smoke")
    kinds = {(c.ic or {}).get("test", "glass") for c in smoke.cases}
    dims = {c.name.split("-")[-1] for c in smoke.cases}
    assert kinds == {"glass", "sod", "sedov", "square", "gresho", "noh", "kh"} and {"1d", "2d", "3d"} <= dims
    assert all(c.bounds for c in smoke.cases)


def test_ladder_expands_into_one_case_per_resolution(tmp_path):
    s = suite_cases.load_suite(str(_write(tmp_path, """
        [[case]]
        name = "l"
        ic = { test = "sod", preset = "ladder-1d" }
        resolutions = [80, 160]
        orders = { L1_rho = 0.5 }
        """)))
    assert [c.name for c in s.cases] == ["l-r80", "l-r160"]
    assert [c.ic["resolution"] for c in s.cases] == [80, 160] and {c.group for c in s.cases} == {"l"}


def test_ladder_order_is_fitted_to_the_size_of_a_signed_error():
    """plateau_rho_err falls from -0.11 to -0.03 as N doubles twice: order 0.97, not 'no points'."""
    recs = [{"group": "noh", "orders": {"plateau_rho_err": 0.5}, "verdict": "pass", "scene": {"resolution": n},
             "metrics": {"plateau_rho_err": e}} for n, e in ((64, -0.1111), (128, -0.05548), (256, -0.02911))]
    (fit,) = suite.ladder_orders(recs)
    assert fit["points"] == 3 and fit["order"] == pytest.approx(0.966, abs=0.005) and fit["verdict"] == "pass"


@pytest.mark.parametrize("body, words", [
    ('[[case]]\nname = "a"\nic = { test = "sod", presett = "ci" }\n', "a'.ic.presett: unknown option"),
    ('[[case]]\nname = "a"\nic = { test = "sod" }\nbounds = { L1_rho = "x" }\n', "bounds.L1_rho: 'x' is not a number"),
    ('[[case]]\nname = "a b"\nic = { test = "sod" }\n', "not a folder-safe name"),
    ('[[case]]\nname = "a"\n', "no relax, ic or par"),
    ('[[case]]\nname = "a"\nic = { test = "nope" }\n', "expected one of 'sod', 'sedov'"),
    ('[[case]]\nname = "a"\nic = { test = "sod" }\nbounds = { L1_rhoo = 0.1 }\n',
     "a'.bounds.L1_rhoo: not a sod metric; expected one of L1_rho"),
    ('[[case]]\nname = "g"\nrelax = { shape = [8, 8], box = [1, 1] }\nbounds = { L1_rho = 0.1 }\n',
     "g'.bounds.L1_rho: not a glass quality metric; expected one of density_noise"),
])
def test_bad_suite_files_give_one_line_naming_the_place(tmp_path, body, words):
    path = _write(tmp_path, body)
    with pytest.raises(UserError) as err:
        suite_cases.load_suite(str(path))
    assert words in str(err.value) and str(path) in str(err.value) and "\n" not in str(err.value)




def test_a_case_judges_an_unmeasurable_metric_as_compare_does_not_judged():
    records = [{"snapshot": "sim.00010", "metrics": {"L1_rho": 0.03, "shock_width": None, "v_noise": None},
                "details": {"unmeasurable": {"shock_width": "no post-shock plateau yet"}},
                "verdict": "fail", "failed": ["L1_P"], "bounds": {"L1_P": 0.01}},
               {"snapshot": "sim.00020", "metrics": {"L1_rho": 0.01, "shock_width": 2.0, "v_noise": None},
                "details": {"unmeasurable": {}}, "verdict": "pass", "failed": [], "bounds": {}}]
    bounds = {"L1_rho": 0.02, "shock_width": 4.0, "v_noise": 0.1}
    failures, not_judged = suite_chain.judge_records(records, bounds)
    assert [(f["metric"], f["snapshot"]) for f in failures] == [("L1_rho", "sim.00010"), ("v_noise", "sim.00010"),
                                                                ("v_noise", "sim.00020")]
    assert not_judged == [{"metric": "shock_width", "max": 4.0, "reason": "no post-shock plateau yet",
                           "snapshot": "sim.00010"}]
    # With preset_bounds compare's own verdicts count too (the metrics the case does not bound).
    failures, _ = suite_chain.judge_records(records, bounds, preset_bounds=True)
    assert ("L1_P", "sim.00010") in [(f["metric"], f["snapshot"]) for f in failures]


def test_run_stage_measures_the_childs_own_cpu_and_memory(tmp_path):
    # 0.3 s of busy CPU and a ~60 MB buffer in the child; the parent's own work does not count
    code = "import time\nb = bytearray(60 * 2**20)\nt = time.process_time()\nwhile time.process_time() - t < 0.3: pass"
    res = suite_stages.run_stage("busy", [sys.executable, "-c", code], tmp_path, tmp_path / "logs")
    assert res.ok and res.cpu_seconds >= 0.29 and res.wall_seconds >= res.cpu_seconds * 0.9
    assert 60 <= res.max_rss_mb < 400
    bad = suite_stages.run_stage("bad", [sys.executable, "-c", "import sys; print('first'); sys.exit('it broke here')"],
                          tmp_path, tmp_path / "logs")
    assert bad.returncode == 1 and bad.error == "bad: exit 1: it broke here"
    assert (tmp_path / "logs" / "bad.out").read_text() == "first\n"


def test_cached_build_runs_a_recipe_once(tmp_path):
    calls = []

    def build(folder):
        calls.append(folder)
        (folder / "x.txt").write_text("made")
        return suite_stages.StageResult("make", [], 0, 0.1, 0.1, 1.0)

    for case in ("c1", "c2"):
        (tmp_path / case / "logs").mkdir(parents=True)
        suite_stages.cached_build(tmp_path / "cache", "k", {"n": 1}, ["x.txt"], build, tmp_path / case)
        assert (tmp_path / case / "x.txt").read_text() == "made"
    assert len(calls) == 1
    suite_stages.cached_build(tmp_path / "cache", "k", {"n": 2}, ["x.txt"], build, tmp_path / "c1")
    assert len(calls) == 2  # another recipe, another build

    def broken(folder):
        return suite_stages.StageResult("make", [], 3, 0.1, 0.1, 1.0, error="make: exit 3: no")
    hit, res = suite_stages.cached_build(tmp_path / "cache", "k", {"n": 3}, ["x.txt"], broken, tmp_path / "c1")
    assert not hit and res.error == "make: exit 3: no"
    entries = [p for p in (tmp_path / "cache" / "k").iterdir() if p.is_dir()]
    assert len(entries) == 2  # the two good recipes; nothing half-made left by the broken one


def _suite_cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "sphtest.cli", "suite", *args], cwd=cwd,
                          capture_output=True, text=True, env=_env(), timeout=600)


@pytest.fixture(scope="module")
def sod_1d_case(tmp_path_factory):
    """The smoke suite's sod-1d case, run once through the CLI."""
    where = tmp_path_factory.mktemp("smoke")
    proc = _suite_cli("smoke", "--case", "sod-1d", "--quiet", "-o", "out", cwd=where)
    return where, proc


def test_smoke_sod_1d_passes_its_bounds_with_the_stated_margin(sod_1d_case):
    where, proc = sod_1d_case
    assert proc.returncode == 0, proc.stdout + proc.stderr
    summary = json.loads((where / "out" / "summary.json").read_text())
    (rec,) = summary["cases"]
    assert rec["verdict"] == "pass" and set(rec["stages"]) == {"ic", "check", "run", "compare", "analytic"}
    # compare's own verdict (its figure, its exit code) on the calibrated preset bounds agrees.
    assert rec["compare_verdict"] == "pass"
    for name, limit in rec["bounds"].items():  # calibrated as measured x 1.5 (or a floor)
        assert abs(rec["metrics"][name]) <= limit / 1.4, name
    assert rec["cost"]["particle_steps"] >= 60 * 225 and rec["cost"]["cpu_seconds"] > 0
    html = (where / "out" / "index.html").read_text()
    assert 'src="sod-1d/figures/analytic.png"' in html and "sod-1d/logs/run.err" in html
    assert "sod-1d" in (where / "out" / "results.csv").read_text().splitlines()[1]


def test_smoke_verdict_flips_when_a_bound_is_tightened_below_the_error(sod_1d_case):
    where, first = sod_1d_case
    start = time.time()
    proc = _suite_cli("smoke", "--case", "sod-1d", "--quiet", "-o", "tight", "--max", "L1_rho=1e-9", cwd=where)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    (rec,) = json.loads((where / "tight" / "summary.json").read_text())["cases"]
    assert rec["verdict"] == "fail" and rec["failed"] == ["L1_rho"]
    assert rec["stages"]["ic"]["cached"]  # the IC came from the first run's cache
    assert "L1_rho=" in proc.stdout and "FAIL" in proc.stdout
    assert time.time() - start < 120


def test_a_failing_stage_is_an_error_verdict_with_its_last_stderr_line(tmp_path):
    path = _write(tmp_path, """
        [[case]]
        name = "bad-kernel"
        ic = { test = "sod", preset = "ci" }
        set = { iKernelType = 9, nSteps = 2 }
        check = false
        bounds = { L1_rho = 1.0 }
        """)
    proc = _suite_cli(str(path), "--quiet", "-o", "out", cwd=tmp_path)
    assert proc.returncode == 3
    (rec,) = json.loads((tmp_path / "out" / "summary.json").read_text())["cases"]
    assert rec["verdict"] == "error" and rec["error"].startswith("run: exit 2:") and "iKernelType" in rec["error"]


@pytest.mark.slow
def test_full_smoke_suite_passes(tmp_path):
    proc = _suite_cli("smoke", "--quiet", "-o", "out", "--cache", str(tmp_path / "fresh-cache"), cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    # Every scene case's compare verdict (preset bounds at its resolution) agrees with the suite's.
    cases = json.loads((tmp_path / "out" / "summary.json").read_text())["cases"]
    verdicts = {r["case"]: r.get("compare_verdict") for r in cases if r["kind"] == "scene"}
    scenes = {c.name for c in suite_cases.load_suite("smoke").cases if c.ic}
    assert set(verdicts) == scenes and len(scenes) >= 10 and set(verdicts.values()) == {"pass"}, verdicts


def test_a_cases_compare_runs_beside_the_next_cases_run(tmp_path, monkeypatch):
    """One case at a time, but the first case's scoring waits here for the second case's
    run to start: done in turn (no overlap), it would wait out its timeout."""
    import threading

    second_started = threading.Event()
    events = []

    def produce(self):
        events.append(f"run {self.case.name}")
        if self.case.name == "b":
            second_started.set()

        def rest():
            overlapped = second_started.wait(timeout=20) if self.case.name == "a" else True
            events.append(f"score {self.case.name} {'beside b' if overlapped else 'alone'}")
            self.record["verdict"] = "pass"
        return rest

    monkeypatch.setattr(suite_chain.CaseRun, "produce", produce)
    s = suite_cases.load_suite(str(_write(tmp_path, """
        [[case]]
        name = "a"
        ic = { test = "sod", preset = "ci" }
        [[case]]
        name = "b"
        ic = { test = "sod", preset = "ci" }
        """)))
    summary = suite.run_suite(s, tmp_path / "out", suite_chain.ChainOptions(cache=tmp_path / "cache"), jobs=1)
    assert events[:2] == ["run a", "run b"] and "score a beside b" in events and "score b beside b" in events
    assert [r["case"] for r in summary["cases"]] == ["a", "b"] and summary["verdict"] == "pass"
    assert all("orders" in r for r in summary["cases"])


def test_builtin_name_wins_over_a_folder_of_that_name(tmp_path, monkeypatch):
    """`sphtest suite smoke` where an earlier run left a folder called smoke."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "smoke").mkdir()
    assert suite_cases.resolve_suite_path("smoke").name == "smoke.toml"
    assert suite_cases.resolve_suite_path("smoke").is_file()
    own = tmp_path / "mine.toml"
    own.write_text("[suite]\nname = 'mine'\n")
    assert suite_cases.resolve_suite_path(str(own)) == own
    with pytest.raises(UserError, match="no such suite file"):
        suite_cases.resolve_suite_path("missing.toml")
    with pytest.raises(UserError, match="not a suite file or built-in suite"):
        suite_cases.resolve_suite_path("nonesuch")


def test_a_running_stage_shows_its_step_and_the_time_left(tmp_path):
    # The thesis's blasts run for many minutes: the display says where the run is and how
    # long the steps left take at the rate of the steps so far.
    (tmp_path / "logs").mkdir()
    (tmp_path / "logs" / "check.out").write_text(json.dumps({"parameters": {"nSteps": 300}}))
    (tmp_path / "sim.steps.jsonl").write_text('{"step": 1}\n' * 7)
    text = suite_chain._stage_text("run", tmp_path, time.monotonic() - 70.0)
    assert text.startswith("run 7/300 steps, 70 s, about 48 min 5") and text.endswith(" s left")
    (tmp_path / "sim.steps.jsonl").write_text('{"step": 1}\n' * 300)
    assert suite_chain._stage_text("run", tmp_path, time.monotonic() - 70.0) == "run 300/300 steps, 70 s"
    assert suite_chain._stage_text("ic", tmp_path, time.monotonic() - 5.0) == "ic, 5 s"


def _blast_records():
    # Two cases' compare records as the thesis suite's blasts leave them (r_s ~ t^0.4).
    def recs(scale):
        return [{"time": t, "metrics": {"shock_radius": scale * 0.9 * t ** 0.4, "shock_radius_exact": 0.9 * t ** 0.4}}
                for t in (0.05, 0.1, 0.15)]
    return [{"case": "ball", "records": recs(1.0), "reference": "the thesis: the radius matches perfectly"},
            {"case": "particle", "records": recs(0.97)}]


def test_a_figure_across_cases_plots_each_cases_snapshots_and_tables_them(tmp_path):
    path = _write(tmp_path, """
        [[case]]
        name = "ball"
        ic = { test = "sedov", preset = "ci" }
        reference = "the thesis: the radius matches perfectly"
        bounds = { shock_radius_err = 0.1 }
        [[case]]
        name = "particle"
        ic = { test = "sedov", preset = "ci", inject = "particle" }
        bounds = { shock_radius_err = 0.1 }
        [[figure]]
        name = "radius"
        title = "r_s(t)"
        cases = ["ball", "particle"]
        y = ["shock_radius", "shock_radius_exact"]
        """)
    loaded = suite_cases.load_suite(str(path))
    assert loaded.cases[0].reference.startswith("the thesis") and loaded.figures[0]["cases"] == ["ball", "particle"]
    rows = suite_figures.series(loaded.figures[0], _blast_records())
    assert [(r["case"], r["time"]) for r in rows][:4] == [("ball", 0.05), ("ball", 0.1), ("ball", 0.15),
                                                          ("particle", 0.05)]
    assert rows[-1]["shock_radius"] == pytest.approx(0.97 * rows[-1]["shock_radius_exact"])
    summary = {"suite": "t", "description": "", "verdict": "pass", "wall_seconds": 1.0, "engine": "sphtest",
               "cases": [dict(r, scene={}, verdict="pass", bounds={}, metrics={}, stages={}, files=[])
                         for r in _blast_records()], "orders": [], "figures": loaded.figures}
    html = suite_report.write_index(tmp_path / "out", summary, "").read_text()
    assert (tmp_path / "out" / "figures" / "radius.png").stat().st_size > 1000
    assert "Across cases" in html and 'src="figures/radius.png"' in html and html.count("<tr") >= 2 + 6
    assert "Reference: the thesis: the radius matches perfectly" in html


def test_a_figure_of_a_case_the_suite_lacks_is_refused_in_one_line(tmp_path):
    path = _write(tmp_path, """
        [[case]]
        name = "ball"
        ic = { test = "sedov", preset = "ci" }
        [[figure]]
        name = "radius"
        cases = ["bal"]
        y = ["shock_radius"]
        """)
    with pytest.raises(UserError, match=r"\[\[figure\]\] #1.cases: 'bal' is not a case of this suite"):
        suite_cases.load_suite(str(path))
    bad = _write(tmp_path, """
        [[case]]
        name = "ball"
        ic = { test = "sedov", preset = "ci" }
        reference = 3
        """, name="r.toml")
    with pytest.raises(UserError, match=r"reference: 3; expected a string"):
        suite_cases.load_suite(str(bad))
