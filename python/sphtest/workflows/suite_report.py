"""What a finished chain suite writes: the printed table, results.csv and the index.html page."""
from __future__ import annotations

import csv
import io
import json
from pathlib import Path

from ..io.atomic import write_text
from . import suite_figures

COST_COLUMNS = ("wall_seconds", "cpu_seconds", "particle_steps", "density_interactions", "force_interactions",
                "neighbour_interactions", "peak_rss_mb", "steps", "engine_seconds", "seconds_per_update",
                "total_wall_seconds", "total_cpu_seconds")


def case_line(rec: dict) -> str:
    """One line saying how a case ended: ``sod-1d: PASS in 4.7 s``, with what failed."""
    wall = rec.get("cost", {}).get("total_wall_seconds") or 0.0
    why = rec.get("error") or ", ".join(rec.get("failed", []))
    return f"{rec['case']}: {rec['verdict'].upper()} in {wall:.1f} s" + (f" ({why})" if why else "")


def summary_text(summary: dict) -> str:
    """The table a finished suite prints: per case (chain) or per case and variant (stability)."""
    if summary.get("kind") == "stability":
        return summary["table"]
    return summary_table(summary["cases"], summary["orders"])


def write_results(out_dir: Path, summary: dict) -> None:
    """Write the results folder: summary.json, results.csv, results.json (what each column is), summary.txt, index.html."""
    records = summary["cases"]
    write_text(out_dir / "summary.json", json.dumps(summary, indent=1, default=str))
    write_results_csv(out_dir / "results.csv", records)
    roles = {"parameters": list(dict.fromkeys(k for r in records for k in r.get("parameters", {}))),
             "metrics": sorted({k for r in records for k in r.get("metrics", {})}), "cost": list(COST_COLUMNS)}
    write_text(out_dir / "results.json", json.dumps({"suite": summary["suite"], "columns": roles}, indent=1))
    text = summary_table(records, summary["orders"])
    write_text(out_dir / "summary.txt", text)
    write_index(out_dir, summary, text)


def _fmt(value) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, float):
        return f"{value:.3g}"
    return str(value)


def summary_table(records: list[dict], orders: list[dict] = ()) -> str:
    """The printed table: case, scene, N, bounded metrics (value/bound), verdict, wall and CPU seconds."""
    rows = [("case", "scene", "N", "metrics (value / max)", "verdict", "wall s", "cpu s")]
    for rec in records:
        scene = rec.get("scene", {})
        label = f"{scene.get('test', '?')} {scene.get('dim', '?')}D"
        if rec["verdict"] == "error":
            metrics = rec.get("error", "")
        elif rec.get("reason"):  # not applicable, hang, crash
            metrics = rec["reason"]
        else:
            failed = set(rec.get("failed", []))
            metrics = "  ".join(f"{name}={_fmt(rec['metrics'].get(name))}/{limit:g}{' FAIL' if name in failed else ''}"
                                for name, limit in rec["bounds"].items())
        cost = rec.get("cost", {})
        rows.append((rec["case"], label, _fmt(rec.get("n_particles")), metrics, rec["verdict"].upper(),
                     f"{cost.get('total_wall_seconds') or 0:.1f}", f"{cost.get('total_cpu_seconds') or 0:.1f}"))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    widths[3] = min(widths[3], 100)
    lines = ["  ".join(cell.ljust(w) if i in (0, 1, 3) else cell.rjust(w) for i, (cell, w) in enumerate(zip(r, widths)))
             for r in rows]
    for o in orders:
        lines.append(f"ladder {o['ladder']}: {o['metric']} order {_fmt(o['order'])} over {o['points']} resolutions "
                     f"(min {o['min_order']:g}) {o['verdict'].upper()}")
    return "\n".join(lines) + "\n"


def flat_row(rec: dict) -> dict:
    """One results-table row of a record: case, verdict, parameters, scene, metrics, cost."""
    code = rec.get("code") or {}
    row = {"case": rec["case"], "verdict": rec["verdict"], "error": rec.get("error", "") or rec.get("reason", ""),
           "code": code.get("name", "sphtest"), "code_version": code.get("version"),
           "code_build": " ".join(f"{k}={v}" for k, v in (code.get("build") or {}).items()
                                  if k not in ("configure", "cflags", "gamma"))}
    for key, value in rec.get("parameters", {}).items():
        row[key] = value
    scene = rec.get("scene", {})
    for key in ("test", "dim", "resolution"):
        row[key] = scene.get(key)
    row["n_particles"] = rec.get("n_particles")
    for key, value in rec.get("metrics", {}).items():
        if isinstance(value, (int, float)) or value is None:
            row[key] = value
    for key in COST_COLUMNS:
        row[key] = rec.get("cost", {}).get(key)
    return row


def write_results_csv(path, records: list[dict]) -> list[dict]:
    """All records as one CSV table (columns: the union over rows, in first-seen order)."""
    rows = [flat_row(r) for r in records]
    columns = list(dict.fromkeys(k for row in rows for k in row))
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=columns, restval="")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: ("" if v is None else v) for k, v in row.items()})
    write_text(path, buf.getvalue())
    return rows


def _figure_captions(case_dir: Path) -> dict:
    """What each figure of a case shows, by file name (compare's, analytic's, relax's)."""
    captions = {}
    for png in case_dir.rglob("*.png"):
        name = png.name
        if name == "analytic.png":
            captions[name] = "the exact solution alone, as `sphtest analytic` writes it"
        elif name.endswith(".metrics.png"):
            captions[name] = "every metric against time, with its bound"
        elif name.endswith("_density.png"):
            captions[name] = "density of the glass before and after the relaxation"
        elif name.endswith("_vrms.png"):
            captions[name] = "RMS velocity and density noise over the relaxation"
        elif name.endswith("_slice.png"):
            captions[name] = "the relaxed particles, coloured by density"
        elif png.parent.name == "figures":
            captions[name] = "the snapshot against the exact solution, residuals, metrics"
    return captions


def write_index(out_dir: Path, summary: dict, table_text: str) -> Path:
    """The suite's static index.html: verdicts, the summary table, every figure and log, relative links.

    The summary table has one row per case and a fixed set of columns (the bounded
    metrics of a case in one cell, a line each), so it fits the page whatever the
    suite; figures are shown at the page's width.
    """
    from . import report_html as h

    sections = [("Summary", [h.text(f"{summary['description']}  Verdict: {summary['verdict'].upper()}, "
                                    f"{summary['wall_seconds']:.1f} s, engine {summary['engine']}, "
                                    f"code {summary.get('code', 'sphtest')}."),
                             h.table(_summary_rows(summary), status_column="verdict"),
                             h.text(table_text, pre=True, folded="the same as printed (plain text)"),
                             h.links([out_dir / "summary.json", out_dir / "results.csv"], out_dir)])]
    if summary.get("orders"):
        sections.append(("Convergence", [h.table(summary["orders"], status_column="verdict")]))
    if summary.get("figures"):
        sections.append(("Across cases", suite_figures.page_blocks(out_dir, summary)))
    for rec in summary["cases"]:
        sections.append((f"{rec['case']}: {rec['verdict']}", _case_blocks(out_dir, rec)))
    return h.write_page(out_dir / "index.html", f"sphtest suite {summary['suite']}", sections)


def _summary_rows(summary: dict) -> list[dict]:
    """The page's summary table: a row per case, its bounded metrics in one cell (an error column if any)."""
    from .report_html import format_cell

    rows = []
    for rec in summary["cases"]:
        scene = rec.get("scene", {})
        failed = set(rec.get("failed", []))
        bounded = [f"{'FAIL ' if name in failed else ''}{name} = {format_cell(rec.get('metrics', {}).get(name))}"
                   f" (max {limit:g})" for name, limit in rec.get("bounds", {}).items()]
        problem = rec.get("error", "") or rec.get("reason", "")  # another code's: not applicable, hang, crash
        rows.append({"case": rec["case"], "scene": f"{scene.get('test', '?')} {scene.get('dim', '?')}D",
                     "N": rec.get("n_particles"), "verdict": rec["verdict"],
                     "bounded metrics: value (max |value|)": bounded or [problem],
                     "error": problem,
                     "wall s": rec.get("cost", {}).get("total_wall_seconds"),
                     "cpu s": rec.get("cost", {}).get("total_cpu_seconds")})
    if not any(r["error"] for r in rows):
        for r in rows:
            del r["error"]
    return rows


def _case_blocks(out_dir: Path, rec: dict) -> list:
    """One case's section: what it is, its metrics and stages, its figures and files."""
    from ..scoring.plots import metric_unit
    from . import report_html as h

    case_dir = out_dir / rec["case"]
    test = rec.get("scene", {}).get("test", "")
    blocks = []
    if rec.get("description"):
        blocks.append(h.text(rec["description"]))
    if rec.get("error"):
        blocks.append(h.text(f"error: {rec['error']}"))
    if rec.get("reference"):
        blocks.append(h.text(f"Reference: {rec['reference']}"))
    if rec.get("reason"):  # another code's run: not applicable, hang, crash
        blocks.append(h.text(f"{rec['verdict']}: {rec['reason']}"))
        if rec.get("last_lines"):
            blocks.append(h.text("\n".join(rec["last_lines"]), pre=True))
    metrics = [{"metric": k, "value": v, "unit": metric_unit(k, test), "max |value|": rec["bounds"].get(k, ""),
                "status": ("fail" if k in rec.get("failed", []) else "pass") if k in rec["bounds"] else ""}
               for k, v in rec.get("metrics", {}).items() if isinstance(v, (int, float)) or v is None]
    blocks.append(h.table(metrics, status_column="status"))
    stages = [{"stage": k, "exit": v["returncode"], "cached": v["cached"], "wall s": v["wall_seconds"],
               "cpu s": v["cpu_seconds"], "peak MB": v["max_rss_mb"], "error": v["error"]}
              for k, v in rec.get("stages", {}).items()]
    blocks.append(h.table(stages))
    pngs = sorted(case_dir.rglob("*.png"), key=lambda p: (p.name == "analytic.png", p.name.endswith(".metrics.png"),
                                                          str(p)))
    blocks.append(h.figures(pngs, out_dir, _figure_captions(case_dir)))
    blocks.append(h.links([case_dir / f for f in rec.get("files", []) if not f.endswith(".png")], out_dir))
    return blocks
