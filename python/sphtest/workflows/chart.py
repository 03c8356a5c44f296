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
OUTPUT_COLUMNS = {"point", "case", "verdict", "error", "test", "n_particles", "time", "folder",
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
    """A short name of a configuration: its varied parameters."""
    short = {"ic.resolution": "N", "resolution": "N", "iKernelType": "kernel", "dConstAlpha": "alpha"}
    return " ".join(f"{short.get(c, c.split('.')[-1])}={row.get(c)}" for c in columns) or str(row.get("point", ""))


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
    for r in rows:
        groups.setdefault(tuple(repr(r.get(c)) for c in others), []).append(r)
    out = []
    for members in groups.values():
        pts = [(m.get(res_col), m.get(metric)) for m in members]
        pts = [(n, e) for n, e in pts if isinstance(n, (int, float)) and isinstance(e, (int, float)) and e > 0]
        if len({n for n, _ in pts}) < 2:
            continue
        fit = fit_order([n for n, _ in pts], [e for _, e in pts])
        out.append({"group": label(members[0], others) or "all", "resolution": res_col, "points": fit.points,
                    "order": fit.order, "prefactor": fit.prefactor, "r2": fit.r2,
                    "_members": sorted(pts)})
    return out


def _plot_pareto(path: Path, rows, front, metric, cost, labels):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    x = np.array([r[cost] for r in rows], dtype=float)
    y = np.array([abs(r[metric]) for r in rows], dtype=float)
    ax.loglog(x, y, "o", color="0.55", label="configurations")
    for xi, yi, text in zip(x, y, labels):
        ax.annotate(text, (xi, yi), fontsize=6, xytext=(3, 3), textcoords="offset points")
    if len(front):
        ax.loglog(x[front], y[front], "-o", color="C3", label="Pareto front")
    ax.set_xlabel(cost.replace("_", " "))
    ax.set_ylabel(metric)
    ax.set_title(f"{metric} against {cost}")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _plot_convergence(path: Path, fits, metric):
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
    ax.set_xlabel(fits[0]["resolution"] if fits else "resolution")
    ax.set_ylabel(metric)
    ax.set_title(f"{metric} against resolution")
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


def _cheapest_row(rows, params, metric: str, cost: str, bound: float) -> dict:
    found = cheapest(rows, metric, cost, bound)
    best = found[0] if found else None
    return {"bound": bound, "config": label(best, params) if best else "none meets it",
            metric: best.get(metric) if best else None, cost: best.get(cost) if best else None,
            "dim": best.get("dim") if best else None, "meeting": len(found)}


def _report_text(pareto_rows, order_rows, cheap_rows, metric: str, cost: str, n_usable: int) -> str:
    text = (f"Pareto front ({metric} against {cost}, {n_usable} configurations):\n"
            + _table_text(pareto_rows, ["config", metric, cost]))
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
    labels = [label(r, params) for r in usable]
    front = pareto_front([r[cost] for r in usable], [abs(r[metric]) for r in usable])
    pareto_rows = [dict(config=labels[i], **{metric: usable[i][metric], cost: usable[i][cost]}) for i in front]
    fits = convergence_groups(rows, params, metric)
    if bounds is None:  # a few error budgets spanning what was measured
        errs = sorted(abs(r[metric]) for r in usable)
        bounds = sorted({float(f"{v:.2g}") for v in np.geomspace(errs[0], errs[-1], 4)}) if errs else []
    cheap_rows = [_cheapest_row(rows, params, metric, cost, b) for b in bounds]
    figures = []
    if usable:
        _plot_pareto(out_dir / "pareto.png", usable, front, metric, cost, labels)
        figures.append(out_dir / "pareto.png")
    if fits:
        _plot_convergence(out_dir / "convergence.png", fits, metric)
        figures.append(out_dir / "convergence.png")
    order_rows = [{k: v for k, v in f.items() if not k.startswith("_")} for f in fits]
    text = _report_text(pareto_rows, order_rows, cheap_rows, metric, cost, len(usable))
    for name, table in (("pareto.csv", pareto_rows), ("convergence.csv", order_rows), ("cheapest.csv", cheap_rows)):
        if table:
            cols = list(table[0])
            write_text(out_dir / name, ",".join(cols) + "\n" + "".join(
                ",".join("" if r.get(c) is None else str(r.get(c)) for c in cols) + "\n" for r in table))
    h.write_page(out_dir / "index.html", f"sphtest chart: {metric} against {cost}", [
        ("Speed against accuracy", [h.figures(figures[:1], out_dir), h.table(pareto_rows)]),
        ("Convergence", [h.figures(figures[1:], out_dir), h.table(order_rows)]),
        ("Cheapest configuration meeting a bound", [h.table(cheap_rows)]),
        ("Report", [h.text(text, pre=True)]),
    ])
    write_text(out_dir / "chart.txt", text)
    return {"pareto": pareto_rows, "orders": order_rows, "cheapest": cheap_rows, "cost": cost, "text": text,
            "figures": [str(f) for f in figures]}
