"""Parameter sweeps: every point of a grid run as a suite case, in parallel, resumable.

Sweep file format (documented in ``configs/sweeps/README.md``)::

    [sweep]
    name = "sod-1d-nsmooth-kernel"
    description = "..."
    threads_per_job = 1                 # engine threads per point (--threads-per-job beats it)
    stage_timeout = 1800                # seconds per stage of a point (--stage-timeout beats it; 0: none)

    [base]                              # a suite case without a name: ic or par+sidecar, set, compare, bounds
    ic = { test = "sod", preset = "ladder-1d", resolution = 160 }
    set = { nSteps = 60, iOutInterval = 60 }

    [grid]                              # cartesian product of the lists
    nSmooth = [4, 5, 6]                 # a run parameter (pkdgrav3 name): `sphtest run --set`
    iKernelType = [0, 2]
    "ic.resolution" = [80, 160, 320]    # an `sphtest ic` option
    # "compare.preset" / "bounds.L1_rho" / "threads" also work as keys

    [[point]]                           # extra single points, each on top of [base]
    nSmooth = 8
    iKernelType = 3

Each point runs in ``<out>/<slug>/`` (the slug names its overrides) and writes
``point.json`` when it is finished, passed, failed or errored; a rerun skips the
points that have one for the same configuration (the whole case table after the
overrides, the contents of the files it names, the engine), so a killed sweep
continues where it stopped and an edit of ``[base]`` runs the points again. Each
stage of a point has a time limit (``stage_timeout``, 1800 s unless the case, the
file or ``--stage-timeout`` says otherwise; 0: none), so one point that never
finishes is recorded as an error and does not block the others. The table of
every point is ``<out>/results.csv`` (and ``results.parquet`` with pyarrow), with
column roles in ``results.json``.
"""
from __future__ import annotations

import copy
import hashlib
import itertools
import json
import os
import re
import shutil
import time
import traceback
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

from ..engine.threads import available_cores, fit_jobs
from ..io.atomic import write_text
from ..io.cache import root as cache_root
from ..io.files import read_text
from ..errors import UserError
from .suite_cases import IC_OPTIONS, case_from_table, tomllib
from .suite_chain import ChainOptions, run_case
from .suite_report import COST_COLUMNS, write_results_csv

POINT_FILE = "point.json"
STAGE_TIMEOUT = 1800.0  # seconds: hours-long stages are the thesis suite's, not a sweep point's
_SLUG_MAX = 96


@dataclass
class Point:
    """One configuration: its folder name, the overrides on [base] and the case table it runs."""

    name: str
    overrides: dict
    table: dict


@dataclass
class Sweep:
    """A base case and the points that vary it."""

    name: str
    path: str
    description: str = ""
    threads_per_job: int = 1
    stage_timeout: float = STAGE_TIMEOUT
    parameters: list = field(default_factory=list)   # the override keys, in file order
    points: list = field(default_factory=list)


def _slug(overrides: dict) -> str:
    if not overrides:
        return "base"
    text = "_".join(f"{k}-{v}" for k, v in overrides.items())
    text = re.sub(r"[^A-Za-z0-9._+-]", "", text.replace(" ", ""))
    if len(text) > _SLUG_MAX:
        digest = hashlib.sha1(json.dumps(overrides, sort_keys=True).encode()).hexdigest()[:10]
        text = text[: _SLUG_MAX - 11] + "-" + digest
    return text


def apply_overrides(base: dict, overrides: dict, path, place) -> dict:
    """The case table of ``base`` with ``overrides`` put where their keys say (ic., compare., bounds., run params)."""
    table = copy.deepcopy(base)
    for key, value in overrides.items():
        head, dot, rest = key.partition(".")
        if dot and head == "ic":
            if rest not in IC_OPTIONS:
                raise UserError(f"{path}: {place}: {key!r}: unknown ic option; expected ic.<{'|'.join(IC_OPTIONS)}>")
            table.setdefault("ic", {})
            if table["ic"] is None:
                raise UserError(f"{path}: {place}: {key!r}: the base has no ic; expected [base] ic = {{...}}")
            table["ic"] = dict(table["ic"], **{rest: value})
        elif dot and head in ("compare", "bounds", "set"):
            table[head] = dict(table.get(head, {}), **{rest: value})
        elif key in ("threads", "check", "analytic"):
            table[key] = value
        elif dot:
            raise UserError(f"{path}: {place}: {key!r}: unknown prefix {head!r}; expected ic., compare., bounds., "
                            "set. or a bare run parameter name")
        else:
            table["set"] = dict(table.get("set", {}), **{key: value})
    return table


def load_sweep(path) -> Sweep:
    """Read a sweep TOML file into its points (grid product, then the listed [[point]]s)."""
    path = Path(path)
    try:
        data = tomllib.loads(read_text(path, "a TOML sweep file (see configs/sweeps/README.md)"))
    except tomllib.TOMLDecodeError as err:
        raise UserError(f"{path}: {err}; expected a TOML sweep file") from None
    unknown = sorted(set(data) - {"sweep", "base", "grid", "point"})
    if unknown:
        raise UserError(f"{path}: [{unknown[0]}]: unknown table; expected [sweep], [base], [grid], [[point]]")
    head = data.get("sweep", {})
    base = data.get("base")
    if not isinstance(base, dict) or not base:
        raise UserError(f"{path}: [base]: missing; expected [base] with ic = {{...}} or par/sidecar")
    if "name" in base:
        raise UserError(f"{path}: [base].name: points are named by their overrides; expected no name")
    grid = data.get("grid", {})
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise UserError(f"{path}: [grid].{key}: {values!r} is not a list; expected e.g. {key} = [1, 2]")
    listed = data.get("point", [])
    if not isinstance(listed, list) or not all(isinstance(p, dict) for p in listed):
        raise UserError(f"{path}: [[point]]: expected tables of overrides")
    combos = [dict(zip(grid, values)) for values in itertools.product(*grid.values())] if grid else []
    if not grid and not listed:
        combos = [{}]
    parameters = list(dict.fromkeys(list(grid) + [k for p in listed for k in p]))
    points, seen = [], {}
    for i, overrides in enumerate(combos + listed):
        place = f"point {i + 1} {overrides}"
        table = apply_overrides(base, overrides, path, place)
        name = _slug(overrides)
        if name in seen:
            raise UserError(f"{path}: {place}: same as point {seen[name]}; expected distinct points")
        seen[name] = i + 1
        table["name"] = name
        case_from_table(table, path, place, base_dir=path.parent)  # validate now, not halfway through
        points.append(Point(name=name, overrides=overrides, table=table))
    tpj = head.get("threads_per_job", 1)
    if not isinstance(tpj, int) or tpj < 1:
        raise UserError(f"{path}: [sweep].threads_per_job: {tpj!r}; expected a whole number >= 1")
    limit = head.get("stage_timeout", STAGE_TIMEOUT)
    if isinstance(limit, bool) or not isinstance(limit, (int, float)) or not 0 <= limit < float("inf"):
        raise UserError(f"{path}: [sweep].stage_timeout: {limit!r}; expected seconds >= 0 (0: no limit)")
    return Sweep(name=str(head.get("name", path.stem)), path=str(path.resolve()),
                 description=str(head.get("description", "")), threads_per_job=tpj, stage_timeout=float(limit),
                 parameters=parameters, points=points)


def configuration(point: Point, base_dir, engine: str | None = None) -> str:
    """A digest of what a point's result depends on: its whole case table (base and
    overrides), the bytes of the files that table names, the engine."""
    digest = hashlib.sha256(json.dumps({"table": point.table, "engine": engine}, sort_keys=True,
                                       default=str).encode())
    for key in ("par", "sidecar"):
        if point.table.get(key):
            named = Path(base_dir) / point.table[key]
            digest.update(key.encode())
            digest.update(named.read_bytes() if named.is_file() else b"(missing)")
    return digest.hexdigest()


def finished(point_dir: Path, config: str) -> dict | None:
    """The point's record if it finished earlier with the same configuration, else None."""
    marker = Path(point_dir) / POINT_FILE
    if not marker.is_file():
        return None
    try:
        rec = json.loads(marker.read_text())
    except ValueError:
        return None
    return rec if isinstance(rec, dict) and rec.get("configuration") == config else None


def run_point(point: Point, point_dir, options: ChainOptions, base_dir: str, watch=None, config: str = "") -> dict:
    """Run one point from scratch in ``point_dir``; write and return its record (``point.json``).

    Top level and picklable, so a Dask worker can run it (``watch``, a progress
    display, only in this process: ``run_case``'s). Any failure, including
    a bad parameter that makes a verb refuse the file, becomes verdict "error"
    with the message; it never raises.
    """
    point_dir = Path(point_dir)
    shutil.rmtree(point_dir, ignore_errors=True)  # a half-done point from a killed sweep starts over
    point_dir.mkdir(parents=True)
    start = time.perf_counter()
    try:
        case = case_from_table(point.table, "sweep", f"point {point.name}", base_dir=Path(base_dir))
        rec = run_case(case, point_dir, options, watch)
    except Exception as exc:  # noqa: BLE001 - recorded, the sweep goes on
        rec = {"case": point.name, "verdict": "error", "error": f"{type(exc).__name__}: {exc}",
               "parameters": dict(point.overrides), "scene": {}, "metrics": {}, "cost": {}, "traceback": traceback.format_exc()}
    rec["point"] = point.name
    rec["overrides"] = point.overrides
    rec["configuration"] = config
    rec["point_seconds"] = time.perf_counter() - start
    write_text(point_dir / POINT_FILE, json.dumps(rec, indent=1, default=str))
    return rec


def _client(address: str):
    try:
        from distributed import Client
    except ImportError:
        raise UserError(f"--scheduler {address}: dask.distributed is not installed; expected "
                        "pip install 'sphtest[dask]'") from None
    if address.endswith(".json") or Path(address).is_file():
        return Client(scheduler_file=address)
    return Client(address)


def jobs_and_threads(sweep: Sweep, jobs: int | None = None, threads_per_job: int | None = None) -> tuple[int, int]:
    """Points at once and engine threads per point: as given (None: not given), else
    the file's threads_per_job and cores / threads jobs; never more threads than cores
    unless both are given, a point's own ``threads`` counted (``fit_jobs``)."""
    widest = max(((p.table.get("threads") or available_cores()) for p in sweep.points if "threads" in p.table),
                 default=0)
    tpj = threads_per_job or sweep.threads_per_job
    return fit_jobs(jobs or max(1, available_cores() // tpj), tpj, jobs_given=jobs is not None,
                    threads_given=threads_per_job is not None, widest=widest)


@dataclass
class _Plan:
    """What a sweep run does: the points to run, the records of those finished earlier."""

    todo: list
    records: dict
    configs: dict
    changed: list   # finished earlier with another configuration: run again


def _plan(sweep: Sweep, out_dir: Path, base_dir: str, engine: str | None, retry_errors: bool) -> _Plan:
    plan = _Plan([], {}, {}, [])
    for point in sweep.points:
        plan.configs[point.name] = configuration(point, base_dir, engine)
        done = finished(out_dir / point.name, plan.configs[point.name])
        if done and (not retry_errors or done.get("verdict") != "error"):
            plan.records[point.name] = done
        else:
            plan.todo.append(point)
            if done is None and (out_dir / point.name / POINT_FILE).is_file():
                plan.changed.append(point.name)
    return plan


def _run_on_dask(scheduler: str, sweep: Sweep, plan: _Plan, out_dir: Path, options, base_dir: str, note, progress):
    from distributed import as_completed as dask_completed
    client = _client(scheduler)
    try:
        futures = [client.submit(run_point, p, str(out_dir / p.name), options, base_dir, None,
                                 plan.configs[p.name], pure=False,
                                 key=f"sphtest-{sweep.name}-{p.name}-{time.time_ns()}") for p in plan.todo]
        if progress is not None:
            progress.running("dask", lambda: f"{sum(not f.done() for f in futures)} points out")
        for fut in dask_completed(futures):
            note(fut.result())
    finally:
        if progress is not None:
            progress.done("dask")
        client.close()


def _run_here(jobs: int, plan: _Plan, out_dir: Path, options, base_dir: str, note, progress):
    if jobs == 1:
        for p in plan.todo:
            note(run_point(p, out_dir / p.name, options, base_dir, progress, plan.configs[p.name]))
        return
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        futures = [pool.submit(run_point, p, out_dir / p.name, options, base_dir, progress, plan.configs[p.name])
                   for p in plan.todo]
        for fut in as_completed(futures):
            note(fut.result())


def run_sweep(sweep: Sweep, out_dir, jobs: int | None = None, threads_per_job: int | None = None,
              scheduler: str | None = None, cache: str | None = None, retry_errors: bool = False,
              progress=None, engine: str | None = None, stage_timeout: float | None = None) -> list[dict]:
    """Run every unfinished point (locally with ``jobs`` at once, or on a Dask scheduler); write the table.

    ``progress`` (a ``sphtest.progress.Progress``) counts the points and shows each
    running point's stage and step (on Dask: how many are out). Returns every point's
    record in sweep order.
    """
    out_dir = Path(out_dir).resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    jobs, tpj = jobs_and_threads(sweep, jobs, threads_per_job)
    limit = sweep.stage_timeout if stage_timeout is None else stage_timeout
    options = ChainOptions(cache=str(cache_root(cache)), threads=tpj,
                           quiet=True, engine=engine, timeout=limit or None)
    base_dir = str(Path(sweep.path).parent)
    plan = _plan(sweep, out_dir, base_dir, engine, retry_errors)
    if progress is not None:
        progress.write(f"sweep {sweep.name}: {len(sweep.points)} points, {len(plan.records)} finished earlier, "
                       f"{len(plan.todo)} to run ({'dask ' + scheduler if scheduler else f'{jobs} jobs'} x {tpj} "
                       "threads)")
        if plan.changed:
            progress.write(f"{len(plan.changed)} finished with another configuration ([base], a file it names or "
                           f"the engine changed since), run again: {', '.join(plan.changed[:5])}"
                           f"{' ...' if len(plan.changed) > 5 else ''}")
        progress.start(len(sweep.points), initial=len(plan.records))

    def note(rec):
        plan.records[rec["point"]] = rec
        if progress is not None:
            extra = rec.get("error") or ", ".join(rec.get("failed", []))
            progress.write(f"{rec['point']}: {rec['verdict'].upper()} in {rec.get('point_seconds', 0):.1f} s"
                           f"{' (' + extra + ')' if extra else ''}")
            progress.update(1)

    if scheduler:
        _run_on_dask(scheduler, sweep, plan, out_dir, options, base_dir, note, progress)
    else:
        _run_here(jobs, plan, out_dir, options, base_dir, note, progress)
    ordered = [plan.records[p.name] for p in sweep.points]
    write_table(out_dir, sweep, ordered)
    return ordered


def write_table(out_dir: Path, sweep: Sweep, records: list[dict]) -> list[dict]:
    """results.csv (+ results.parquet with pyarrow) and results.json (column roles and records)."""
    for rec in records:
        rec.setdefault("case", rec.get("point"))
    rows = write_results_csv(out_dir / "results.csv", [dict(r, case=r["point"]) for r in records])
    columns = list(dict.fromkeys(k for row in rows for k in row))
    metrics = sorted({k for r in records for k, v in r.get("metrics", {}).items()
                      if isinstance(v, (int, float)) or v is None})
    roles = {"parameters": sweep.parameters, "metrics": metrics, "cost": list(COST_COLUMNS), "all": columns}
    write_text(out_dir / "results.json", json.dumps({"sweep": sweep.name, "path": sweep.path, "columns": roles,
                                                     "points": records}, indent=1, default=str))
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return rows
    tmp = out_dir / ".results.parquet.tmp"
    try:
        table = pa.Table.from_pylist([{c: (None if row.get(c) == "" else row.get(c)) for c in columns}
                                      for row in rows])
        pq.write_table(table, tmp)
    except (pa.ArrowException, ValueError, TypeError):  # mixed types in a column: the CSV has it all
        tmp.unlink(missing_ok=True)
        return rows
    os.replace(tmp, out_dir / "results.parquet")
    return rows
