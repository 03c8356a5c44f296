"""Test suites: declarative TOML cases run as chains of sphtest verbs, scored against bounds.

A suite file (:mod:`sphtest.workflows.suite_cases`) lists cases; each case runs as a
chain of verbs in its own folder (:mod:`sphtest.workflows.suite_chain`, each stage a
measured subprocess from :mod:`sphtest.workflows.suite_stages`); the whole suite is
judged here (the cases' verdicts and the ladders' convergence orders) and written up by
:mod:`sphtest.workflows.suite_report`. A suite of kind "stability" runs
:mod:`sphtest.workflows.stability`'s cases instead.
"""
from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
from pathlib import Path

from .. import __version__
from ..engine.threads import available_cores, fit_jobs
from ..errors import UserError
from .suite_cases import Case, Suite
from .suite_chain import ChainOptions, run_case, start_case
from .suite_report import case_line, write_results


# ----------------------------------------------------------------------------- convergence

def ladder_orders(records: list[dict]) -> list[dict]:
    """Fitted convergence orders per ladder (cases sharing a group) for each metric the ladder bounds."""
    from .chart import fit_order

    groups: dict[str, list[dict]] = {}
    for rec in records:
        if rec.get("group"):
            groups.setdefault(rec["group"], []).append(rec)
    out = []
    for group, recs in groups.items():
        orders = recs[0].get("orders") or {}
        for metric, minimum in orders.items():
            pts = [(r["scene"].get("resolution"), r["metrics"].get(metric)) for r in recs
                   if r["verdict"] in ("pass", "fail")]
            # Bounds are on |value|, and so is the order (a signed error may be negative).
            pts = [(n, abs(e)) for n, e in pts if n and e is not None and e != 0]
            fit = fit_order([n for n, _ in pts], [e for _, e in pts]) if len(pts) >= 2 else None
            order = fit.order if fit else None
            ok = order is not None and order >= minimum
            out.append({"ladder": group, "metric": metric, "points": len(pts), "order": order,
                        "min_order": minimum, "verdict": "pass" if ok else "fail",
                        "r2": fit.r2 if fit else None})
    return out


# ----------------------------------------------------------------------------- a whole suite

def selected_cases(suite: Suite, only: list[str] | None) -> list:
    """The suite's cases named in ``only`` (a case or a ladder's name), all without it."""
    cases = suite.cases
    if not only:
        return cases
    groups = {getattr(c, "group", None) for c in cases} - {None}
    for name in only:
        if name not in {c.name for c in cases} | groups:
            raise UserError(f"--case {name}: not in suite {suite.name!r}; expected one of "
                            f"{', '.join(c.name for c in cases)}")
    return [c for c in cases if c.name in only or getattr(c, "group", None) in only]


def jobs_and_threads(suite: Suite, cases, jobs: int | None = None, threads: int | None = None) -> tuple[int, int]:
    """Cases at once and engine threads per case: ``jobs``/``threads`` as given (None:
    not given), else the suite's, else 1 job with all cores; never more threads
    than cores unless both are given (``sphtest.engine.threads.fit_jobs``)."""
    own = [getattr(c, "threads", None) for c in cases]
    widest = max(((t or available_cores()) for t in own if t is not None), default=0)
    return fit_jobs(jobs if jobs is not None else suite.jobs, threads if threads is not None else suite.threads,
                    jobs_given=jobs is not None, threads_given=threads is not None, widest=widest)


def run_suite(suite: Suite, out_dir, options: ChainOptions, only: list[str] | None = None,
              jobs: int | None = None, threads: int | None = None, watch=None) -> dict:
    """Run the suite's cases (those named in ``only``, if given) and write the results folder.

    ``jobs``/``threads``: the user's (None: the suite's, fitted to the cores by
    ``jobs_and_threads``; the threads replace ``options.threads``; when neither the
    user nor the suite names them they are each case's ceiling, not its count).
    Writes ``<out>/<case>/...``, ``summary.json``, ``results.csv``, ``summary.txt`` and
    ``index.html``. Returns the summary {suite, verdict, cases: [records], orders}.
    ``watch`` (a ``sphtest.progress.Progress``) counts the cases and shows the running ones.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    cases = selected_cases(suite, only)
    ceiling = threads is None and suite.threads is None
    jobs, threads = jobs_and_threads(suite, cases, jobs, threads)
    options = replace(options, threads=threads, threads_ceiling=ceiling)
    if suite.kind == "stability":
        from . import stability
        return stability.run_suite(suite, cases, out_dir, options, watch)
    start = time.perf_counter()

    if watch is not None:
        watch.start(len(cases))

    def done(case: Case, rec: dict) -> dict:
        rec["orders"] = case.orders
        if watch is not None:
            watch.write(case_line(rec))
            watch.update(1)
        return rec

    if jobs == 1:
        # One case at a time, but a case's compare and analytic (one core, a minute for
        # a 128^3 blast's snapshots) run beside the next case's ic and run.
        with ThreadPoolExecutor(max_workers=1) as scorer:
            pending = [start_case(c, out_dir / c.name, options, watch, scorer, on_done=lambda rec, c=c: done(c, rec))
                       for c in cases]
            records = [f.result() for f in pending]
    else:
        with ThreadPoolExecutor(max_workers=jobs) as pool:
            records = list(pool.map(lambda c: done(c, run_case(c, out_dir / c.name, options, watch)), cases))
    orders = ladder_orders(records)
    verdict = "pass"
    if any(r["verdict"] == "error" for r in records):
        verdict = "error"
    elif any(r["verdict"] in ("fail", "hang", "crash") for r in records) or any(o["verdict"] == "fail" for o in orders):
        verdict = "fail"
    summary = {"suite": suite.name, "description": suite.description, "path": suite.path, "version": __version__,
               "verdict": verdict, "wall_seconds": time.perf_counter() - start, "engine": options.engine or "sphtest",
               "code": options.code, "jobs": jobs, "threads": threads, "max_bounds": options.max_bounds,
               "cases": records, "orders": orders, "figures": suite.figures}
    write_results(out_dir, summary)
    return summary
