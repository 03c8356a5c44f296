"""`sphtest chart` across codes: one colour per code, error against time to solution and cost per update,
each code's Pareto front and that of all codes, the code's version and build in the table."""
import csv

import pytest

from sphtest import cli
from sphtest.workflows import chart_codes

COLUMNS = ["case", "verdict", "error", "code", "code_version", "code_build", "n_particles", "L1_rho",
           "wall_seconds", "engine_seconds", "particle_steps"]


def _table(folder, code, rows):
    folder.mkdir(parents=True)
    with open(folder / "results.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, COLUMNS)
        writer.writeheader()
        for case, verdict, err, wall, seconds, updates in rows:
            writer.writerow({"case": case, "verdict": verdict, "code": code, "code_version": f"{code or 'x'}.10",
                             "code_build": "dimension=3" if code != "builtin" else "", "n_particles": 100,
                             "L1_rho": err, "wall_seconds": wall, "engine_seconds": seconds,
                             "particle_steps": updates, "error": "" if verdict in ("pass", "fail") else "why"})
    return folder


@pytest.fixture
def three(tmp_path):
    return [
        _table(tmp_path / "smoke", "", [("a", "pass", 0.010, 2.0, 1.0, 1e6), ("b", "pass", 0.020, 1.0, 0.5, 1e6)]),
        _table(tmp_path / "smoke-swift", "swift", [("a", "pass", 0.012, 4.0, 3.0, 1e6),
                                                   ("b", "fail", 0.005, 8.0, 6.0, 1e6),
                                                   ("c", "not applicable", "", "", "", "")]),
        _table(tmp_path / "smoke-pkdgrav3", "pkdgrav3", [("a", "pass", 0.011, 9.0, 8.0, 1e6),
                                                         ("b", "hang", "", 50.0, "", "")]),
    ]


def test_fronts_per_code_and_of_all(three):
    rows = chart_codes.load_rows(three)
    assert {r["code"] for r in rows} == {"sphtest", "swift", "pkdgrav3"}        # an empty code column is sphtest's
    here = chart_codes.usable(rows, "L1_rho", "wall_seconds")
    assert len(here) == 5                                                     # n/a and hang are not charted
    fronts = chart_codes.fronts(here, "L1_rho", "wall_seconds")
    assert [(r["code"], r["case"]) for r in fronts["all codes"]] == [("sphtest", "b"), ("sphtest", "a"), ("swift", "b")]
    assert [r["case"] for r in fronts["swift"]] == ["a", "b"] and [r["case"] for r in fronts["pkdgrav3"]] == ["a"]
    assert rows[0]["seconds_per_update"] == pytest.approx(1e-6)               # engine seconds over updates
    per_update = chart_codes.fronts(chart_codes.usable(rows, "L1_rho", "seconds_per_update"), "L1_rho",
                                    "seconds_per_update")
    assert [(r["code"], r["case"]) for r in per_update["all codes"]] == [("sphtest", "b"), ("sphtest", "a"),
                                                                         ("swift", "b")]


def test_chart_cli_draws_three_codes_on_one_figure(three, tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["chart", *map(str, three), "-o", str(tmp_path / "out")])
    assert exit_info.value.code == 0
    out = capsys.readouterr().out
    assert (tmp_path / "out" / "codes.png").stat().st_size > 20_000
    assert "swift: version swift.10; dimension=3" in out and "pkdgrav3: version pkdgrav3.10" in out
    assert "Not on the chart" in out and "hang" in out
    listed = list(csv.DictReader(open(tmp_path / "out" / "codes.csv")))
    assert {r["code"] for r in listed} == {"sphtest", "swift", "pkdgrav3"}
    fronts = list(csv.DictReader(open(tmp_path / "out" / "fronts.csv")))
    assert {r["front"] for r in fronts} == {"sphtest", "swift", "pkdgrav3", "all codes"}
