"""Speed against accuracy across codes: several results tables (one per code) on one chart.

Each row is a case run on one code (``code``, ``code_version``, ``code_build`` columns
of `sphtest suite --code`; a table without them is the built-in engine's). Two costs:
time to solution (the run's wall seconds) and cost per particle update (the code's own
seconds over its particle updates, by its own logs). One colour per code; the Pareto
front of each code (thin) and of all codes (thick, black).
"""
from __future__ import annotations

from pathlib import Path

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


MARKERS = "os^DvPX*<>ph"


def _not_charted(rows: list[dict], metric: str) -> str:
    """One line per code counting the cases left off the chart: by verdict, or without the metric."""
    parts = []
    for code in dict.fromkeys(r["code"] for r in rows):
        counts = {}
        for r in rows:
            if r["code"] != code:
                continue
            why = r.get("verdict") if r.get("verdict") not in ("pass", "fail") else None
            if why is None and not isinstance(r.get(metric), (int, float)):
                why = f"without {metric}"
            if why:
                counts[why] = counts.get(why, 0) + 1
        if counts:
            parts.append(f"{code}: " + ", ".join(f"{n} {v}" for v, n in counts.items()))
    return "not on the chart: " + "; ".join(parts) if parts else ""


def _plot(path: Path, rows: list[dict], metric: str):
    """Colour: the code; marker: the case (the same case on every code reads across); hollow: a failed bound."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.ticker import FuncFormatter

    codes = list(dict.fromkeys(r["code"] for r in rows))
    colours = {code: f"C{i % 10}" for i, code in enumerate(codes)}
    cases = list(dict.fromkeys(r.get("case", "") for r in usable(rows, metric, "wall_seconds")))
    markers = {case: MARKERS[i % len(MARKERS)] for i, case in enumerate(cases)}
    fig, axes = plt.subplots(1, 2, figsize=(13, 6))
    for ax, (cost, title) in zip(axes, COSTS.items()):
        here = usable(rows, metric, cost)
        for r in here:
            colour = colours[r["code"]]
            ax.loglog(r[cost], abs(r[metric]), markers.get(r.get("case", ""), "o"), ms=9, mew=1.6, color=colour,
                      mfc=colour if r.get("verdict") == "pass" else "none")
        for code, front in fronts(here, metric, cost).items():
            x = [r[cost] for r in front]
            y = [abs(r[metric]) for r in front]
            if code == "all codes":
                ax.loglog(x, y, "-", color="k", lw=2.2, alpha=0.45, zorder=0)
            else:
                ax.loglog(x, y, "--", color=colours[code], lw=1, zorder=0)
        ax.margins(0.12)
        for axis in (ax.xaxis, ax.yaxis):  # 1, 2, 5 per decade: no crowded labels over a short range
            axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
            axis.set_minor_formatter(FuncFormatter(lambda v, _: f"{v:g}" if f"{v:.0e}"[0] in "25" else ""))
        ax.set_xlabel(title)
        ax.set_ylabel(f"|{metric}|")
        ax.set_title(f"{metric} against {title.split(' [')[0]}")
        ax.grid(True, which="both", alpha=0.3)
    versions = {}
    for r in rows:
        versions.setdefault(r["code"], None)
        versions[r["code"]] = versions[r["code"]] or r.get("code_version")
    handles = [Line2D([], [], ls="", marker="o", ms=9, color=colours[c], label=f"{c} {versions[c] or ''}".strip())
               for c in codes]
    handles += [Line2D([], [], ls="--", color="grey", lw=1, label="Pareto front of a code"),
                Line2D([], [], ls="-", color="k", lw=2.2, alpha=0.45, label="Pareto front, all codes")]
    handles += [Line2D([], [], ls="", marker=markers[c], ms=9, color="grey",
                       label=c) for c in cases]
    handles += [Line2D([], [], ls="", marker="o", ms=9, mew=1.6, color="grey", mfc="none", label="a bound failed")]
    fig.legend(handles=handles, loc="lower center", ncol=(len(handles) + 1) // 2, fontsize=9, frameon=False)
    note = _not_charted(rows, metric)
    fig.suptitle(f"|{metric}| per case, one colour per code, one marker per case (filled: every bound met)"
                 + (f"\n{note}" if note else ""), fontsize=10)
    fig.tight_layout(rect=(0, 0.11, 1, 1))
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
