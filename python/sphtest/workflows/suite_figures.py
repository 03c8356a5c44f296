"""Figures across a chain suite's cases: compare's metrics of every snapshot against time.

A suite file may declare, beside its cases,

    [[figure]]
    name = "sedov-shock-radius"                     # figures/<name>.png in the results folder
    title = "Sedov shock radius against time"
    cases = ["sedov-3d-ball", "sedov-3d-particle"]  # the cases' compared snapshots (compare.snapshots = "all")
    y = ["shock_radius", "shock_radius_exact"]      # metrics of compare's records

and each case a ``reference``: what the source of the scene (the thesis) shows and
states, printed beside the case's own numbers on the results page.
"""
from __future__ import annotations

import textwrap
from pathlib import Path

from ..errors import UserError

FIGURE_KEYS = ("name", "title", "cases", "y")


def figures_from_tables(path, tables, case_names) -> list[dict]:
    """The ``[[figure]]`` tables, checked against the suite's cases."""
    if not isinstance(tables, list):
        raise UserError(f"{path}: [[figure]]: not a list of tables; expected [[figure]] tables")
    out = []
    for i, table in enumerate(tables):
        place = f"[[figure]] #{i + 1}"
        if not isinstance(table, dict):
            raise UserError(f"{path}: {place}: not a table; expected name, title, cases, y")
        unknown = sorted(set(table) - set(FIGURE_KEYS))
        if unknown:
            raise UserError(f"{path}: {place}: unknown key {unknown[0]!r}; expected one of {', '.join(FIGURE_KEYS)}")
        name = table.get("name")
        if not isinstance(name, str) or not name or not all(ch.isalnum() or ch in "-_" for ch in name):
            raise UserError(f"{path}: {place}.name: {name!r}; expected a file-safe name such as \"sedov-radius\"")
        for key in ("cases", "y"):
            value = table.get(key)
            if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
                raise UserError(f"{path}: {place}.{key}: {value!r}; expected a list of names")
        missing = [c for c in table["cases"] if c not in case_names]
        if missing:
            raise UserError(f"{path}: {place}.cases: {missing[0]!r} is not a case of this suite; expected one of "
                            f"{', '.join(case_names)}")
        out.append({"name": name, "title": str(table.get("title", name)), "cases": list(table["cases"]),
                    "y": list(table["y"])})
    return out


def series(figure: dict, records: list[dict]) -> list[dict]:
    """Rows {case, time, <metric>: value} of the figure's cases, one per compared snapshot, in time order."""
    by_case = {r["case"]: r for r in records}
    rows = []
    for name in figure["cases"]:
        for snap in (by_case.get(name) or {}).get("records", []):
            metrics = snap.get("metrics", {})
            rows.append({"case": name, "time": snap.get("time"), **{m: metrics.get(m) for m in figure["y"]}})
    return sorted(rows, key=lambda r: (figure["cases"].index(r["case"]), r["time"] if r["time"] is not None else 0))


def write_figure(figure: dict, rows: list[dict], path: Path) -> Path | None:
    """One line per case and metric against time (a metric shared by all cases, e.g. an exact value, dashed)."""
    if not rows:
        return None
    from matplotlib.figure import Figure

    from ..scoring.plots import save_png

    fig = Figure(figsize=(7, 4.5))
    ax = fig.add_subplot()
    for c, name in enumerate(figure["cases"]):
        mine = [r for r in rows if r["case"] == name and r["time"] is not None]
        for k, metric in enumerate(figure["y"]):
            pts = [(r["time"], r[metric]) for r in mine if r.get(metric) is not None]
            if pts:
                t, v = zip(*pts)
                ax.plot(t, v, marker="o" if k == 0 else None, linestyle="-" if k == 0 else "--", color=f"C{c}",
                        label=f"{name}: {metric}")
    ax.set_xlabel("time (code units)")
    ax.set_title(textwrap.fill(figure["title"], 64))  # a long title on two lines, not cut at the edge
    ax.legend(fontsize="small")
    fig.tight_layout()
    save_png(fig, path)
    return path


def page_blocks(out_dir: Path, summary: dict) -> list[str]:
    """The results page's blocks for the summary's figures: each figure and its numbers."""
    from . import report_html as h

    blocks = []
    for figure in summary.get("figures", []):
        rows = series(figure, summary["cases"])
        path = write_figure(figure, rows, Path(out_dir) / "figures" / f"{figure['name']}.png")
        blocks.append(h.text(figure["title"]))
        blocks.append(h.figures([path], out_dir) if path else h.text("(no compared snapshots)"))
        blocks.append(h.table(rows))
    return blocks
