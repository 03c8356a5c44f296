"""Speed against accuracy across codes: several results tables (one per code) on one chart.

Each row is a case run on one code (``code``, ``code_version``, ``code_build`` columns
of `sphtest suite --code`; a table without them is the built-in engine's). Two costs:
time to solution (the run's wall seconds) and cost per particle update (the code's own
seconds over its particle updates, by its own logs). One colour per code; the Pareto
front of each code (thin) and of all codes (thick, black).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .chart import load_table, pareto_front
from .. import codes
from ..errors import UserError

COSTS = {"wall_seconds": "time to solution [s]", "seconds_per_update": "cost per particle update [s]"}
CODE_COLUMNS = ("code", "code_version", "code_build")


def _per_update(row: dict):
    value = row.get("seconds_per_update")
    if isinstance(value, (int, float)) and value > 0:
        return value
    seconds, updates = row.get("engine_seconds"), row.get("particle_steps")
    if isinstance(seconds, (int, float)) and isinstance(updates, (int, float)) and updates > 0 and seconds > 0:
        return seconds / updates
    return None


def load_rows(results: list) -> list[dict]:
    """Every row of every table, with its code (``builtin`` where the table has none) and its folder."""
    import csv

    rows = []
    for path in results:
        table, _ = load_table(path)
        csv_path = Path(path) / "results.csv" if Path(path).is_dir() else Path(path)
        with open(csv_path, newline="") as fh:  # the code columns as written ("2026.04" is a version)
            raw = list(csv.DictReader(fh))
        for row, text in zip(table, raw):
            row = dict(row)
            row.update({c: text.get(c) or None for c in CODE_COLUMNS})
            row["code"] = codes.canonical(row.get("code") or "sphtest")
            row["seconds_per_update"] = _per_update(row)
            row["results"] = str(path)
            rows.append(row)
    return rows


def usable(rows: list[dict], metric: str, cost: str) -> list[dict]:
    return [r for r in rows if r.get("verdict") in ("pass", "fail") and isinstance(r.get(metric), (int, float))
            and r[metric] != 0 and isinstance(r.get(cost), (int, float)) and r[cost] > 0]


def fronts(rows: list[dict], metric: str, cost: str) -> dict:
    """``{code: [rows on its front]}`` and ``{"all codes": [...]}``, cheapest first."""
    out = {}
    for code in dict.fromkeys(r["code"] for r in rows):
        mine = [r for r in rows if r["code"] == code]
        out[code] = [mine[i] for i in pareto_front([r[cost] for r in mine], [abs(r[metric]) for r in mine])]
    out["all codes"] = [rows[i] for i in pareto_front([r[cost] for r in rows], [abs(r[metric]) for r in rows])]
    return out


def _plot(path: Path, rows: list[dict], metric: str):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    codes = list(dict.fromkeys(r["code"] for r in rows))
    colours = {code: f"C{i % 10}" for i, code in enumerate(codes)}
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.5))
    for ax, (cost, title) in zip(axes, COSTS.items()):
        here = usable(rows, metric, cost)
        for code in codes:
            mine = [r for r in here if r["code"] == code]
            if not mine:
                continue
            x = np.array([r[cost] for r in mine])
            y = np.array([abs(r[metric]) for r in mine])
            version = mine[0].get("code_version")
            ax.loglog(x, y, "o", color=colours[code], label=f"{code} {version or ''}".strip())
            for r in mine:
                ax.annotate(str(r.get("case", "")), (r[cost], abs(r[metric])), fontsize=6, xytext=(3, 3),
                            textcoords="offset points", color=colours[code])
        for code, front in fronts(here, metric, cost).items():
            if len(front) < 1:
                continue
            x = [r[cost] for r in front]
            y = [abs(r[metric]) for r in front]
            if code == "all codes":
                ax.loglog(x, y, "-", color="k", lw=2.2, alpha=0.6, label="Pareto front, all codes")
            else:
                ax.loglog(x, y, "--", color=colours[code], lw=1)
        ax.set_xlabel(title)
        ax.set_ylabel(f"|{metric}|")
        ax.set_title(f"{metric} against {title.split(' [')[0]}")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("one colour per code; dashed: each code's Pareto front", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fmt(value) -> str:
    if value is None or value == "":
        return "n/a"
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def _table(rows: list[dict], columns: list[str]) -> str:
    cells = [columns] + [[_fmt(r.get(c)) for c in columns] for r in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(columns))]
    return "\n".join("  ".join(v.ljust(w) for v, w in zip(row, widths)) for row in cells) + "\n"


def make_code_chart(results: list, out_dir, metric: str = "L1_rho") -> dict:
    """codes.png (error against both costs, per code and all), codes.csv, fronts.csv, index.html, chart.txt."""
    from . import report_html as h
    from ..io.atomic import write_text

    rows = load_rows(results)
    if not any(metric in r for r in rows):
        raise UserError(f"{results[0]}: no column {metric!r} in any table; expected a metric such as L1_rho")
    shown = usable(rows, metric, "wall_seconds")
    if not shown:
        raise UserError(f"{', '.join(map(str, results))}: no case with both {metric} and a run time; expected "
                        "results of `sphtest suite` (cases that ran and were compared)")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    _plot(out_dir / "codes.png", rows, metric)
    columns = ["code", "code_version", "case", "n_particles", metric, "wall_seconds", "seconds_per_update",
               "particle_steps", "steps", "verdict", "code_build"]
    listed = [r for r in rows if r.get("verdict") in ("pass", "fail") or r.get("error")]
    front_rows = []
    for cost in COSTS:
        for code, front in fronts(usable(rows, metric, cost), metric, cost).items():
            front_rows += [{"cost": cost, "front": code, "code": r["code"], "case": r.get("case"),
                            metric: r.get(metric), "value": r.get(cost)} for r in front]
    for name, table, cols in (("codes.csv", listed, columns),
                              ("fronts.csv", front_rows, ["cost", "front", "code", "case", metric, "value"])):
        write_text(out_dir / name, ",".join(cols) + "\n" + "".join(
            ",".join(_fmt(r.get(c)).replace(",", ";") if r.get(c) is not None else "" for c in cols) + "\n"
            for r in table))
    versions = {}
    for r in rows:  # the first row of each code that says (a case not run does not)
        if r["code"] not in versions or (versions[r["code"]][0] is None and r.get("code_version")):
            versions[r["code"]] = (r.get("code_version"), r.get("code_build"))
    text = "Codes:\n" + "".join(f"  {code}: version {_fmt(v)}; {_fmt(b)}\n" for code, (v, b) in versions.items())
    text += f"\nCases ({metric}, time to solution, cost per particle update):\n" + _table(listed, columns[:-1])
    for cost, title in COSTS.items():
        text += f"\nPareto fronts, {metric} against {title}:\n" + _table(
            [r for r in front_rows if r["cost"] == cost], ["front", "code", "case", metric, "value"])
    not_run = [dict(r, error=str(r.get("error") or "")[:120]) for r in rows if r.get("verdict") not in ("pass", "fail")]
    if not_run:
        text += "\nNot on the chart (not applicable, hang, crash, error):\n" + _table(
            not_run, ["code", "case", "verdict", "error"])
    write_text(out_dir / "chart.txt", text)
    h.write_page(out_dir / "index.html", f"sphtest chart across codes: {metric}", [
        ("Error against cost, one colour per code", [h.figures([out_dir / "codes.png"], out_dir),
                                                     h.table([{c: r.get(c) for c in columns} for r in listed])]),
        ("Pareto fronts", [h.table(front_rows)]),
        ("Report", [h.text(text, pre=True)]),
    ])
    return {"rows": listed, "fronts": front_rows, "text": text, "figures": [str(out_dir / "codes.png")],
            "codes": list(versions)}
