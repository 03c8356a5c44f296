"""The stability suite's reports: the case x variant matrix as Markdown, CSV, JSON, a figure and a page."""
from __future__ import annotations

import csv
import io
import json
from pathlib import Path

from ..io.atomic import write_text
from . import report_html
from .report_html import format_cell

RECORD_KEYS = ("case", "variant", "expected", "observed", "detector", "value", "threshold", "ok", "seconds")


def _also_text(also: dict, reason: str = "") -> str:
    """The side measurements; first, why a variant did not run or was not judged (on another code)."""
    text = ", ".join(f"{k}={format_cell(v)}" for k, v in also.items() if k != "ic_seconds" and v is not None)
    return "; ".join(t for t in (reason, text) if t)


def table_rows(records: list[dict]) -> list[dict]:
    """The matrix as flat rows: the record keys plus the side measurements as one text column."""
    return [{**{k: r[k] for k in RECORD_KEYS}, "also": _also_text(r.get("also", {}), r.get("reason", ""))} for r in records]


def markdown(records: list[dict]) -> str:
    """The case x variant matrix as a Markdown table."""
    cols = list(RECORD_KEYS) + ["also"]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for row in table_rows(records):
        cells = [format_cell(row[c]) if c != "seconds" else f"{row[c]:.2f}" for c in cols]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def csv_text(records: list[dict]) -> str:
    """The matrix as CSV (one row per case x variant)."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(RECORD_KEYS) + ["also"], lineterminator="\n")
    writer.writeheader()
    for row in table_rows(records):
        writer.writerow({k: ("" if v is None else v) for k, v in row.items()})
    return buf.getvalue()


def ok_text(record: dict) -> str:
    """ok / NOT OK; n/a (the variant is not applicable on the code) or not judged (its pair did not run)."""
    if record["ok"] is None:
        return "n/a" if record["observed"] == "not applicable" else "not judged"
    return "ok" if record["ok"] else "NOT OK"


def plain_table(records: list[dict]) -> str:
    """The matrix for a terminal."""
    rows = [[r["case"], r["variant"], r["expected"], r["observed"], r["detector"], format_cell(r["value"]),
             format_cell(r["threshold"]), ok_text(r), f"{r['seconds']:.1f}"] for r in records]
    head = ["case", "variant", "expected", "observed", "detector", "value", "threshold", "ok", "s"]
    widths = [max(len(str(x)) for x in col) for col in zip(head, *rows)]
    fmt = "  ".join(f"{{:{w}}}" for w in widths)
    return "\n".join(fmt.format(*row) for row in [head] + rows) + "\n"


def write_reports(records: list[dict], cases, out_dir: Path) -> dict:
    """stability.md / .csv / .json, the matrix figure and index.html in ``out_dir``."""
    from . import plots_stability

    out_dir = Path(out_dir)
    paths = {"markdown": out_dir / "stability.md", "csv": out_dir / "stability.csv",
             "json": out_dir / "stability.json", "figure": out_dir / "stability.png",
             "index": out_dir / "index.html"}
    write_text(paths["markdown"], "# Stability suite\n\n" + markdown(records))
    write_text(paths["csv"], csv_text(records))
    write_text(paths["json"], json.dumps(records, indent=1) + "\n")
    plots_stability.matrix_figure(records, paths["figure"])
    bad = [r for r in records if r["ok"] is False]
    summary = (f"{len(records)} case x variant runs, {len(records) - len(bad)} as expected"
               + (f"; NOT as expected: {', '.join(r['case'] + '/' + r['variant'] for r in bad)}" if bad else "")
               + f"; {sum(r['seconds'] for r in records):.0f} s in all.")
    rows = [{**row, "status": {True: "pass", False: "fail"}.get(row["ok"], "skip")} for row in table_rows(records)]
    sections = [("Matrix", [report_html.text(summary), report_html.figures([paths["figure"]], out_dir),
                            report_html.table(rows, list(RECORD_KEYS) + ["also"], status_column="status"),
                            report_html.links([paths["markdown"], paths["csv"], paths["json"]], out_dir)])]
    for case in cases:
        mine = [r for r in records if r["case"] == case.name]
        if not mine:
            continue
        blocks = [report_html.text(f"{case.title}. Detector: {case.detector}, threshold {format_cell(case.threshold)}."
                                   + (f" Thesis {case.thesis}." if case.thesis else ""))]
        for r in mine:
            blocks.append(report_html.text(f"{r['variant']} (expected {r['expected']}, observed {r['observed']}): "
                                           f"{r['note']} {json.dumps(r['changes'])}; {_also_text(r['also'], r.get('reason', ''))}"))
            folder = out_dir / case.name / r["variant"]
            if folder.is_dir():
                blocks.append(report_html.links(sorted(p for p in folder.iterdir()
                                                       if p.suffix in (".par", ".json")), out_dir))
        blocks.append(report_html.figures([out_dir / f for r in mine for f in r["figures"]], out_dir))
        sections.append((case.name, blocks))
    report_html.write_page(paths["index"], "sphtest stability suite", sections)
    return paths
