"""`sphtest chart RESULTS`: speed against accuracy, convergence orders, the cheapest good-enough run."""
from __future__ import annotations

from pathlib import Path

import click

from . import SHORT_HELP


@click.command("chart", short_help=SHORT_HELP["chart"])
@click.argument("results", nargs=-1, required=True, type=click.Path(exists=True, path_type=Path))
@click.option("-o", "--output", "out_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Folder for the figures, tables and index.html [default: RESULTS/chart].")
@click.option("--metric", default="L1_rho", show_default=True,
              help="Error metric (a column of the table; |value| is charted).")
@click.option("--cost", default=None,
              help="Cost column: engine_seconds (the engine's time in its steps, from .steps.jsonl), "
                   "wall_seconds or cpu_seconds (the whole run process, Python start-up and IC reading "
                   "included), particle_steps, neighbour_interactions, peak_rss_mb [default: engine_seconds, "
                   "else wall_seconds when the code wrote no step records].")
@click.option("--bound", "bounds", type=float, multiple=True,
              help="Error budget: list the cheapest configuration with |metric| <= X (repeatable) "
                   "[default: four budgets spanning the measured errors].")
def command(results, out_dir, metric, cost, bounds):
    """Chart RESULTS (a sweep or suite folder, or its results.csv; several: across codes).

    Writes pareto.png (error against cost, log-log, every configuration labelled,
    the Pareto front drawn), convergence.png (error against resolution with the
    least-squares order per group of the other parameters), pareto.csv,
    convergence.csv, cheapest.csv and index.html; prints the Pareto front, the
    fitted orders and the cheapest configuration that meets each error bound.

    Several RESULTS (e.g. `sphtest suite smoke` run with --code builtin, swift and
    pkdgrav3), or one table holding several codes, give codes.png instead: the error
    against time to solution and against cost per particle update, one colour per
    code, each code's Pareto front and that of all codes, with codes.csv (code,
    version, build options per case), fronts.csv, chart.txt and index.html
    [default folder: chart-codes beside the first RESULTS].
    """
    from ..workflows import chart, chart_codes

    codes = {r["code"] for r in chart_codes.load_rows(list(results))}
    if len(results) > 1 or len(codes) > 1:
        first = results[0] if results[0].is_dir() else results[0].parent
        report = chart_codes.make_code_chart(list(results), out_dir or first.parent / "chart-codes", metric=metric)
        click.echo(report["text"], nl=False)
        click.echo(f"figures: {', '.join(report['figures'])}")
        return 0
    results = results[0]
    results_dir = results if results.is_dir() else results.parent
    report = chart.make_chart(results, out_dir or results_dir / "chart", metric=metric, cost=cost,
                              bounds=list(bounds) or None)
    click.echo(report["text"], nl=False)
    click.echo(f"figures: {', '.join(report['figures']) or 'none'}")
    return 0
