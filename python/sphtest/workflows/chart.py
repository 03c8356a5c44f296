"""Speed against accuracy: Pareto fronts, convergence orders and the cheapest run that is good enough.

Works on a results table (``results.csv`` of ``sphtest sweep`` or ``sphtest suite``):
one row per configuration with its parameters, error metrics and cost columns.
"""
from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import UserError
from ..io.files import read_text

# Columns that are results or bookkeeping, never a configuration's parameter.
OUTPUT_COLUMNS = {"point", "case", "verdict", "error", "test", "dim", "n_particles", "time", "folder",
                  "wall_seconds", "cpu_seconds", "particle_steps", "density_interactions", "force_interactions",
                  "neighbour_interactions", "peak_rss_mb", "steps", "engine_seconds", "total_wall_seconds",
                  "total_cpu_seconds", "seconds_per_update", "code", "code_version", "code_build"}
# Columns that say how finely a scene is resolved (the x axis of a convergence fit).
RESOLUTION_COLUMNS = ("resolution", "ic.resolution", "n_particles")


@dataclass
class OrderFit:
    """err ~ prefactor * resolution^(-order), by least squares in log-log."""

    order: float
    prefactor: float
    r2: float
    points: int


def pareto_front(costs, errors) -> np.ndarray:
    """Indices of the configurations no other beats on both cost and error, cheapest first.

    A point is dominated when another is no worse in both and better in one; NaN
    points are never on the front. Equal (cost, error) duplicates all stay.
    """
    c = np.asarray(costs, dtype=float)
    e = np.asarray(errors, dtype=float)
    ok = np.isfinite(c) & np.isfinite(e)
    idx = np.flatnonzero(ok)
    # sort by cost, then error; a point is on the front iff its error is below every cheaper point's
    order = idx[np.lexsort((e[idx], c[idx]))]
    front = []
    best = math.inf
    best_cost = None
    for i in order:  # one pass over configurations (tens to thousands), not particles
        if e[i] < best or (e[i] == best and c[i] == best_cost):
            if e[i] < best:
                best, best_cost = e[i], c[i]
            front.append(i)
    return np.array(front, dtype=int)


def fit_order(resolutions, errors) -> OrderFit:
    """Least-squares fit of log(err) = log(A) - p log(N); order p (positive when errors fall)."""
    n = np.asarray(resolutions, dtype=float)
    e = np.asarray(errors, dtype=float)
    ok = np.isfinite(n) & np.isfinite(e) & (n > 0) & (e > 0)
    n, e = n[ok], e[ok]
    if n.size < 2 or np.unique(n).size < 2:
        raise UserError(f"convergence fit: {n.size} usable points at {np.unique(n).size} resolutions; "
                        "expected at least 2 resolutions with errors > 0")
    x, y = np.log(n), np.log(e)
    slope, intercept = np.polyfit(x, y, 1)
    resid = y - (intercept + slope * x)
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum(resid ** 2)) / ss_tot if ss_tot > 0 else 1.0
    return OrderFit(order=float(-slope), prefactor=float(math.exp(intercept)), r2=r2, points=int(n.size))


def _number(text):
    if text is None or text == "":
        return None
    try:
        value = float(text)
    except ValueError:
        return text
    return int(value) if value.is_integer() and "." not in text and "e" not in text.lower() else value


def load_table(path) -> tuple[list[dict], dict]:
    """Rows of a results CSV (numbers parsed) and its column roles (from results.json when present)."""
    path = Path(path)
    if path.is_dir():
        path = path / "results.csv"
    if not path.exists():
        raise UserError(f"{path}: no such results table; expected a sweep/suite folder or its results.csv")
    text = read_text(path, "a results table (results.csv)")
    rows = [{k: _number(v) for k, v in row.items()} for row in csv.DictReader(io.StringIO(text, newline=""))]
    roles = {}
    meta = path.with_suffix(".json")
    if meta.is_file():
        try:
            roles = json.loads(read_text(meta, "the results table's roles (results.json)")).get("columns", {})
        except (ValueError, UserError, AttributeError):
            roles = {}
    return rows, roles


def parameter_columns(rows: list[dict], roles: dict, metrics: set) -> list[str]:
    """Parameters that vary between rows (from the table's roles, else every non-output column)."""
    columns = roles.get("parameters") or [c for c in (rows[0] if rows else {})
                                          if c not in OUTPUT_COLUMNS and c not in metrics]
    return [c for c in columns if len({repr(r.get(c)) for r in rows}) > 1]


def label(row: dict, columns: list[str]) -> str:
    """A short name of a configuration: its varied parameters (those it sets)."""
    short = {"ic.resolution": "N", "resolution": "N", "iKernelType": "kernel", "dConstAlpha": "alpha"}
    return (" ".join(f"{short.get(c, c.split('.')[-1])}={row.get(c)}" for c in columns
                     if row.get(c) is not None and row.get(c) != "")
            or str(row.get("point") or row.get("case") or ""))


def scene_group(row: dict) -> str:
    """The scene a configuration runs, ``sod 1D``: a front is drawn per scene (a 1D tube is
    not a cheaper 3D one)."""
    dim = row.get("dim")
    test = row.get("test")
    return " ".join(p for p in (str(test) if test else "", f"{dim}D" if dim not in (None, "") else "") if p) or "all"


def table_kind(path) -> str | None:
    """"suite" or "sweep": which verb wrote the table (its results.json says), else None."""
    path = Path(path)
    meta = (path / "results.json") if path.is_dir() else path.with_suffix(".json")
    try:
        data = json.loads(meta.read_text())
    except (OSError, ValueError):
        return None
    return "suite" if "suite" in data else ("sweep" if "sweep" in data else None)


# Cost columns and what they are, for axis labels.
COST_LABELS = {"engine_seconds": "engine seconds in the run's steps [s]", "wall_seconds": "run wall seconds [s]",
               "cpu_seconds": "run CPU seconds [s]", "particle_steps": "particle updates",
               "neighbour_interactions": "neighbour interactions", "peak_rss_mb": "peak memory [MB]",
               "total_wall_seconds": "wall seconds of every stage [s]",
               "total_cpu_seconds": "CPU seconds of every stage [s]"}


def cheapest(rows: list[dict], metric: str, cost: str, bound: float) -> list[dict]:
    """Rows with |metric| <= bound, cheapest first."""
    good = [r for r in rows if isinstance(r.get(metric), (int, float)) and isinstance(r.get(cost), (int, float))
            and abs(r[metric]) <= bound]
    return sorted(good, key=lambda r: r[cost])


def convergence_groups(rows: list[dict], params: list[str], metric: str) -> list[dict]:
    """Order fits per group of the other varied parameters, over the resolution column."""
    res_col = next((c for c in RESOLUTION_COLUMNS if c in params), None)
    if res_col is None:
        res_col = next((c for c in RESOLUTION_COLUMNS if len({r.get(c) for r in rows if r.get(c) is not None}) > 1),
                       None)
    if res_col is None:
        return []
    others = [c for c in params if c not in RESOLUTION_COLUMNS]
    groups: dict[tuple, list[dict]] = {}
    for r in rows:  # a scene (test, dimension) never shares a fit with another
        groups.setdefault((scene_group(r),) + tuple(repr(r.get(c)) for c in others), []).append(r)
    scenes = {key[0] for key in groups}
    out = []
    for members in groups.values():
        pts = [(m.get(res_col), m.get(metric)) for m in members]
        pts = [(n, e) for n, e in pts if isinstance(n, (int, float)) and isinstance(e, (int, float)) and e > 0]
        if len({n for n, _ in pts}) < 2:
            continue
        fit = fit_order([n for n, _ in pts], [e for _, e in pts])
        name = label(members[0], others) if others else ""
        if len(scenes) > 1 or not name:
            name = " ".join(p for p in (scene_group(members[0]), name) if p)
        out.append({"group": name, "resolution": res_col, "points": fit.points,
                    "order": fit.order, "prefactor": fit.prefactor, "r2": fit.r2,
                    "_members": sorted(pts)})
    return out


def _place_labels(fig, ax, points, texts, fontsize=7):
    """Annotate ``points`` (data coordinates) with ``texts`` where they overlap no earlier label:
    a few offsets around each point are tried in turn (display coordinates)."""
    renderer = fig.canvas.get_renderer()
    placed = []
    offsets = [(5, 4), (5, -11), (-5, 4), (-5, -11), (5, 15), (5, -22), (-5, 15), (-5, -22)]
    for (x, y), text in zip(points, texts):
        for dx, dy in offsets:
            note = ax.annotate(text, (x, y), xytext=(dx, dy), textcoords="offset points", fontsize=fontsize,
                               ha="left" if dx > 0 else "right", color="0.15")
            box = note.get_window_extent(renderer).expanded(1.05, 1.15)
            if not any(box.overlaps(other) for other in placed) or (dx, dy) == offsets[-1]:
                placed.append(box)
                break
            note.remove()


def _plot_pareto(path: Path, rows, front, metric, cost, labels, groups):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from ..scoring.plots import metric_unit

    fig, ax = plt.subplots(figsize=(10, 6.5))
    x = np.array([r[cost] for r in rows], dtype=float)
    y = np.array([abs(r[metric]) for r in rows], dtype=float)
    names = sorted(set(groups))
    on_front = set(int(i) for i in front)
    for k, name in enumerate(names):
        color, marker = f"C{k % 10}", "osD^v<>p"[k % 8]
        members = [i for i in range(len(rows)) if groups[i] == name]
        ax.loglog(x[members], y[members], marker, ls="none", color=color, alpha=0.35, ms=6,
                  label=f"{name}: {len(members)} configuration{'s' if len(members) != 1 else ''}")
        best = sorted((i for i in members if i in on_front), key=lambda i: x[i])
        ax.loglog(x[best], y[best], "-", marker=marker, color=color, lw=1.4, ms=6, label=f"{name}: Pareto front")
    # Every point named when there are few; else only the fronts (the table lists them all).
    named = range(len(rows)) if len(rows) <= 16 else sorted(on_front)
    fig.canvas.draw()
    _place_labels(fig, ax, [(x[i], y[i]) for i in named], [labels[i] for i in named])
    unit = metric_unit(metric, rows[0].get("test") or "")
    ax.set_xlabel(COST_LABELS.get(cost, cost.replace("_", " ")))
    ax.set_ylabel(f"|{metric}|" + (f" [{unit}]" if unit else ""))
    ax.set_title(f"|{metric}| against {cost}: {len(rows)} configurations, a Pareto front per scene "
                 "(none is beaten on both)", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _plot_convergence(path: Path, fits, metric, test: str = ""):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    for i, fit in enumerate(fits):
        n = np.array([p[0] for p in fit["_members"]], dtype=float)
        e = np.array([p[1] for p in fit["_members"]], dtype=float)
        color = f"C{i % 10}"
        ax.loglog(n, e, "o", color=color)
        grid = np.geomspace(n.min(), n.max(), 20)
        ax.loglog(grid, fit["prefactor"] * grid ** (-fit["order"]), "-", color=color,
                  label=f"{fit['group']}: order {fit['order']:.2f}")
    from ..scoring.plots import metric_unit

    res_col = fits[0]["resolution"] if fits else "resolution"
    meaning = {"n_particles": "particles"}.get(res_col, "particles along x (Sod: dense side) or per axis (Sedov)")
    ax.set_xlabel(f"{res_col}: {meaning}")
    unit = metric_unit(metric, test)
    ax.set_ylabel(f"|{metric}|" + (f" [{unit}]" if unit else ""))
    ax.set_title(f"|{metric}| against resolution: least-squares fit |err| = A N^-order per group", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _table_text(rows: list[dict], columns: list[str]) -> str:
    def fmt(v):
        return f"{v:.4g}" if isinstance(v, float) else ("n/a" if v is None else str(v))
    cells = [columns] + [[fmt(r.get(c)) for c in columns] for r in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(columns))]
    return "\n".join("  ".join(v.ljust(w) for v, w in zip(row, widths)) for row in cells) + "\n"


def _cheapest_row(rows, name_of, metric: str, cost: str, bound: float) -> dict:
    found = cheapest(rows, metric, cost, bound)
    best = found[0] if found else None
    return {"bound": bound, "config": name_of(best) if best else "none meets it",
            metric: best.get(metric) if best else None, cost: best.get(cost) if best else None,
            "dim": best.get("dim") if best else None, "meeting": len(found)}


def _report_text(pareto_rows, order_rows, cheap_rows, metric: str, cost: str, n_usable: int) -> str:
    text = (f"Pareto front per scene ({metric} against {cost}, {n_usable} configurations):\n"
            + _table_text(pareto_rows, ["scene", "config", metric, cost]))
    if order_rows:
        text += "\nConvergence order (least squares in log-log):\n" + _table_text(
            order_rows, ["group", "resolution", "points", "order", "r2"])
    text += f"\nCheapest configuration with |{metric}| <= bound:\n" + _table_text(
        cheap_rows, ["bound", "config", metric, cost, "dim", "meeting"])
    return text


# The default cost: the engine's own seconds in its steps. A run process's wall and CPU
# seconds include Python's start-up and the IC's reading, which dominate small runs.
DEFAULT_COST = "engine_seconds"
# When no row has engine seconds (another code, which writes no .steps.jsonl).
FALLBACK_COST = "wall_seconds"


def default_cost(rows: list[dict]) -> str:
    """``engine_seconds`` if any row has it, else ``wall_seconds``."""
    if any(isinstance(r.get(DEFAULT_COST), (int, float)) and r[DEFAULT_COST] > 0 for r in rows):
        return DEFAULT_COST
    return FALLBACK_COST


def _fronts(usable: list[dict], groups: list, metric: str, cost: str) -> list[int]:
    """Indices into ``usable`` on the Pareto front of cost against |metric|, one front per scene."""
    front = []
    for name in sorted(set(groups)):  # a front per scene: 1D, 2D and 3D runs are not alternatives
        members = [i for i, g in enumerate(groups) if g == name]
        front += [members[j] for j in pareto_front([usable[i][cost] for i in members],
                                                   [abs(usable[i][metric]) for i in members])]
    return front


def _write_tables(out_dir: Path, tables: dict) -> None:
    """Each non-empty table as ``out_dir/<name>`` CSV (columns: its first row's keys)."""
    from ..io.atomic import write_text

    for name, table in tables.items():
        if table:
            cols = list(table[0])
            write_text(out_dir / name, ",".join(cols) + "\n" + "".join(
                ",".join("" if r.get(c) is None else str(r.get(c)) for c in cols) + "\n" for r in table))


def make_chart(results, out_dir, metric: str = "L1_rho", cost: str | None = None,
               bounds: list[float] | None = None) -> dict:
    """Figures (pareto.png, convergence.png), CSV tables and index.html for a results table.

    ``cost`` None takes :func:`default_cost`. Returns {"pareto": rows, "orders": fits,
    "cheapest": rows per bound, "cost": the cost column, "text": printable report}.
    """
    from . import report_html as h
    from ..io.atomic import write_text

    rows, roles = load_table(results)
    if not rows:
        raise UserError(f"{results}: no rows; expected a results table with at least one configuration")
    cost = cost or default_cost(rows)
    for name in (metric, cost):
        if name not in rows[0]:
            raise UserError(f"{results}: no column {name!r}; expected one of {', '.join(rows[0])}")
    metrics = set(roles.get("metrics", [])) | {metric}
    params = parameter_columns(rows, roles, metrics)
    usable = [r for r in rows if isinstance(r.get(metric), (int, float)) and isinstance(r.get(cost), (int, float))
              and r[cost] > 0 and r[metric] != 0]
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    by_case = table_kind(results) == "suite"  # a suite's cases are named; a sweep's points by their parameters

    def name_of(row):
        return str(row.get("case")) if by_case and row.get("case") else label(row, params)
    labels = [name_of(r) for r in usable]
    groups = [scene_group(r) for r in usable]
    front = _fronts(usable, groups, metric, cost)
    pareto_rows = [dict(scene=groups[i], config=labels[i], **{metric: usable[i][metric], cost: usable[i][cost]})
                   for i in front]
    fits = convergence_groups(rows, params, metric)
    if bounds is None:  # a few error budgets spanning what was measured
        errs = sorted(abs(r[metric]) for r in usable)
        bounds = sorted({float(f"{v:.2g}") for v in np.geomspace(errs[0], errs[-1], 4)}) if errs else []
    cheap_rows = [_cheapest_row(rows, name_of, metric, cost, b) for b in bounds]
    figures = []
    if usable:
        _plot_pareto(out_dir / "pareto.png", usable, front, metric, cost, labels, groups)
        figures.append(out_dir / "pareto.png")
    if fits:
        _plot_convergence(out_dir / "convergence.png", fits, metric, str(rows[0].get("test") or ""))
        figures.append(out_dir / "convergence.png")
    order_rows = [{k: v for k, v in f.items() if not k.startswith("_")} for f in fits]
    text = _report_text(pareto_rows, order_rows, cheap_rows, metric, cost, len(usable))
    _write_tables(out_dir, {"pareto.csv": pareto_rows, "convergence.csv": order_rows, "cheapest.csv": cheap_rows})
    h.write_page(out_dir / "index.html", f"sphtest chart: {metric} against {cost}", [
        ("Speed against accuracy", [h.figures(figures[:1], out_dir), h.table(pareto_rows)]),
        ("Convergence", [h.figures(figures[1:], out_dir), h.table(order_rows)]),
        ("Cheapest configuration meeting a bound", [h.table(cheap_rows)]),
        ("Report", [h.text(text, pre=True)]),
    ])
    write_text(out_dir / "chart.txt", text)
    return {"pareto": pareto_rows, "orders": order_rows, "cheapest": cheap_rows, "cost": cost, "text": text,
            "figures": [str(f) for f in figures]}
