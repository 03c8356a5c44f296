"""One case's chain: relax -> ic -> check -> run -> compare -> analytic, judged against its bounds.

Each stage is a subprocess of the sphtest CLI (``python -m sphtest.cli VERB ...``,
:mod:`sphtest.workflows.suite_stages`) run in the case's folder, so the chain depends
only on the verbs' command lines. The case's record goes to ``<case>/record.json``.
"""
from __future__ import annotations

import json
import time
from concurrent.futures import Future
from dataclasses import asdict, dataclass, field
from pathlib import Path

from .. import codes
from ..glass.quality import QUALITY_METRICS
from ..io.atomic import write_text
from ..scoring.judge import judge
from . import suite_codes
from .suite_cases import Case
from .suite_stages import StageResult, cached_build, run_stage, sphtest_argv

# Files a cached IC consists of; the case folder gets them under the same prefix.
IC_PREFIX = "sim"
IC_SUFFIXES = (".tipsy", ".par", ".json")


@dataclass
class ChainOptions:
    """Settings shared by every case of a run (picklable: Dask workers get a copy)."""

    cache: str
    threads: int = 0
    # threads is a ceiling (OMP_NUM_THREADS), the verbs pick their count by the particle
    # count under it (--threads 0), unless a case sets its own: nobody asked for a number.
    threads_ceiling: bool = False
    engine: str | None = None
    max_bounds: dict = field(default_factory=dict)
    quiet: bool = False
    timeout: float | None = None
    code: str = "sphtest"           # the code every case runs on (sphtest.codes)
    code_paths: tuple = ()          # its binaries (--code-path)
    budget: float | None = None     # wall-clock budget of another code's run, seconds
    stall: float | None = None      # no-progress watch of another code's run, seconds
    reference: dict = field(default_factory=dict)   # {case: the built-in engine's run seconds}
    code_options: tuple = ()        # NAME=VALUE options of the driver (--code-option)


def _flag_value(value) -> str:
    if isinstance(value, (list, tuple)):
        return ",".join(map(str, value))
    if isinstance(value, dict):
        return ",".join(f"{k}={v}" for k, v in value.items())
    return str(value)


def _set_value(value) -> str:
    """A parameter value as `sphtest run --set` reads it (a Python literal)."""
    if isinstance(value, bool):
        return "True" if value else "False"
    return repr(value)


def _read_json(path: Path):
    with open(path) as fh:
        return json.load(fh)


def _steps_done(case_dir: Path) -> int:
    """Base steps the case's run has finished: lines of its ``.steps.jsonl`` so far."""
    try:
        with open(case_dir / f"{IC_PREFIX}.steps.jsonl", "rb") as fh:
            return fh.read().count(b"\n")
    except OSError:
        return 0


def _steps_total(case_dir: Path) -> int | None:
    """The run's nSteps, from the check stage's JSON (None when check did not run)."""
    try:
        value = _read_json(case_dir / "logs" / "check.out")["parameters"]["nSteps"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    value = value[0] if isinstance(value, list) and value else value
    return value if isinstance(value, int) else None


def _option(argv: list, flag: str):
    """The value after ``flag`` in a stage's argv (None when absent)."""
    argv = [str(a) for a in argv]
    return argv[argv.index(flag) + 1] if flag in argv[:-1] else None


def _stage_text(name: str, case_dir: Path, started: float, argv: list = ()) -> str:
    """What a running stage is doing, for a progress display: ``run 23/60 steps, 12 s, about 19 s left``.

    The time left assumes the steps to come cost what the steps so far did on average
    (a blast's first steps cost more, so early on it is an overestimate). Another code's
    run writes no step records: ``run on pkdgrav3, 390 s of its 589 s budget``.
    """
    from ..progress import duration

    seconds = time.monotonic() - started
    elapsed = f"{seconds:.0f} s"
    code = _option(argv, "--code") if name == "run" else None
    if code and not codes.is_builtin(code):
        budget = _option(argv, "--budget")
        return f"run on {code}, {elapsed}" + (f" of its {float(budget):.0f} s budget" if budget else "")
    text = name
    left = ""
    if name == "run":
        total, done = _steps_total(case_dir), _steps_done(case_dir)
        text += f" {done}{f'/{total}' if total else ''} steps"
        if total and 0 < done < total:
            left = f", about {duration(seconds * (total - done) / done)} left"
    return f"{text}, {elapsed}{left}"


class StageFailed(Exception):
    """A stage of a case failed; the message is the case's error."""


def judge_records(records: list[dict], bounds: dict, preset_bounds: bool = False) -> tuple[list, list]:
    """(failures, not judged) of a case over its compared snapshots' records, each tagged with its snapshot.

    The case's ``bounds`` are judged on every record by the one judge; with
    ``preset_bounds`` also compare's own preset verdicts count (the metrics the case
    does not bound itself).
    """
    failures, not_judged = [], []
    for rec in records:
        judged = judge(rec.get("metrics", {}), bounds, rec.get("details", {}).get("unmeasurable"))
        failures.extend(dict(f, snapshot=rec.get("snapshot")) for f in judged.failures)
        not_judged.extend(dict(f, snapshot=rec.get("snapshot")) for f in judged.not_judged)
        if preset_bounds and rec.get("verdict") == "fail":
            for name in rec.get("failed", []):
                if name not in bounds:
                    failures.append({"metric": name, "value": rec.get("metrics", {}).get(name),
                                     "max": rec.get("bounds", {}).get(name), "by": None,
                                     "snapshot": rec.get("snapshot")})
    return failures, not_judged


class CaseRun:
    """One case's chain in its folder: the stages run so far and the record they fill."""

    def __init__(self, case: Case, case_dir, options: ChainOptions, watch=None):
        self.case, self.options, self.watch = case, options, watch
        self.dir = Path(case_dir).resolve()
        self.logs = self.dir / "logs"
        self.logs.mkdir(parents=True, exist_ok=True)
        self.cache = Path(options.cache).resolve()
        self.bounds = {**case.bounds, **options.max_bounds}
        self.threads = case.threads if case.threads is not None else options.threads
        # What the verbs' --threads get: 0 (by the particle count, OMP_NUM_THREADS = self.threads) or the count.
        self.thread_arg = 0 if case.threads is None and options.threads_ceiling else self.threads
        self.stages: dict[str, StageResult] = {}
        self.external = suite_codes.is_external(options)
        self.driver = codes.get(options.code if self.external else "sphtest")
        self.run_record = None   # another code's <out>.run.json
        self.record = {"case": case.name, "kind": case.kind, "group": case.group, "description": case.description,
                       "parameters": case.parameters(), "n_particles": None,
                       "scene": {k: v for k, v in (case.ic or {}).items() if k in ("test", "dim", "resolution")},
                       "metrics": {}, "records": [], "bounds": self.bounds, "verdict": "error", "failed": [],
                       "error": "", "stages": {}, "cost": {}, "files": [],
                       "reference": case.reference}

    def stage(self, name: str, argv: list, cwd: Path | None = None, log_dir: Path | None = None,
              ok_codes=(0,), check: bool = True) -> StageResult:
        """Run one verb; a failed one (exit not in ``ok_codes``) ends the case with its error, if ``check``."""
        if self.watch is not None:
            started = time.monotonic()
            self.watch.running(self.case.name, lambda: _stage_text(name, self.dir, started, argv))
        res = run_stage(name, argv, cwd or self.dir, log_dir or self.logs,
                        timeout=self.case.timeout or self.options.timeout, threads=self.threads)
        self.stages[name] = res
        if check and res.returncode not in ok_codes:
            raise StageFailed(res.error)
        return res

    def cached_stage(self, name: str, args: list, recipe: dict, files: list[str]) -> None:
        """The verb that makes ``files`` (relax, ic), run into the cache unless its recipe is there."""
        argv = sphtest_argv(*args)
        hit, res = cached_build(self.cache, name, recipe, files,
                                lambda folder: self.stage(name, argv, cwd=folder, log_dir=folder, check=False),
                                self.dir)
        if hit:
            self.stages[name] = StageResult(name, argv, 0, 0.0, 0.0, 0.0, cached=True)
        elif not res.ok:
            raise StageFailed(res.error)

    def finish(self, error: str = "") -> dict:
        """The record with the stages' costs and the case's files, written to ``record.json``."""
        record, stages = self.record, self.stages
        record["stages"] = {k: {kk: vv for kk, vv in asdict(v).items() if kk != "name"} for k, v in stages.items()}
        record["error"] = error
        if error:
            record["verdict"] = "error"
        run = stages.get("run")
        cost = {"wall_seconds": run.wall_seconds if run else None, "cpu_seconds": run.cpu_seconds if run else None,
                "peak_rss_mb": run.max_rss_mb if run else None,
                "total_wall_seconds": sum(s.wall_seconds for s in stages.values()),
                "total_cpu_seconds": sum(s.cpu_seconds for s in stages.values())}
        cost.update(self.driver.cost(self.dir, IC_PREFIX) if run else {})
        if self.run_record is not None:
            cost.update(suite_codes.cost_columns(self.run_record))
        cost["seconds_per_update"] = suite_codes.seconds_per_update(cost)
        record["cost"] = cost
        record["code"] = suite_codes.code_columns(self.run_record, self.options.code, self.external)
        record["files"] = sorted(str(p.relative_to(self.dir)) for p in self.dir.rglob("*")
                                 if p.is_file() and p.suffix in (".png", ".json", ".csv", ".out", ".err", ".par",
                                                                  ".log", ".jsonl"))
        write_text(self.dir / "record.json", json.dumps(record, indent=1, default=str))
        if self.watch is not None:
            self.watch.done(self.case.name)
        return record

    # -- the stages ---------------------------------------------------------------------
    def glass(self) -> None:
        """A glass case: relax (cached), then the bounds on the glass's quality."""
        if self.external:
            suite_codes.not_applicable(self.record, f"a glass case relaxes with sphtest's own engine; "
                                                    f"--code {self.options.code} does not apply")
        recipe = dict(self.case.relax)
        args = ["relax"]
        for key, value in recipe.items():
            args += [f"--{key.replace('_', '-')}", _flag_value(value)]
        args += ["--threads", self.thread_arg, "--quiet", "-o", "glass.tipsy"]
        self.cached_stage("relax", args, recipe, ["glass.tipsy", "glass.json"])
        side = _read_json(self.dir / "glass.json")
        quality = {k: v for k, v in side.get("quality", {}).items() if isinstance(v, (int, float))}
        record = self.record
        record["scene"] = {"test": "glass", "dim": side.get("dim"), "shape": side.get("shape")}
        record["n_particles"] = side.get("n")
        record["metrics"] = quality
        # A bounded figure the glass did not report (no grid: no structure factor) fails.
        judged = judge({k: quality.get(k) for k in QUALITY_METRICS}, self.bounds)
        record["failed"], record["failures"], record["verdict"] = judged.failed, judged.failures, judged.verdict

    def initial_conditions(self) -> tuple[Path, Path, dict]:
        """(parameter file, sidecar, the parameters to set): `sphtest ic` (cached) or the case's own ``par``."""
        case = self.case
        if case.par is None:
            recipe = dict(case.ic)
            args = ["ic", recipe.pop("test")]
            for key, value in recipe.items():
                args += [f"--{key}", _flag_value(value)]
            args += ["--cache", self.cache, "--quiet", "-o", IC_PREFIX]
            self.cached_stage("ic", args, dict(case.ic), [IC_PREFIX + s for s in IC_SUFFIXES])
            return self.dir / f"{IC_PREFIX}.par", self.dir / f"{IC_PREFIX}.json", dict(case.set)
        parfile = Path(case.par)
        from ..io import params as params_mod  # only to make the input file absolute
        infile = params_mod.load(parfile, strict=False)["achInFile"]
        sets = {"achInFile": str((parfile.parent / str(infile)).resolve()), "achOutName": IC_PREFIX}
        sets.update(case.set)
        return parfile, Path(case.sidecar), sets

    def read_scene(self, sidecar: Path) -> dict:
        try:
            scene = _read_json(sidecar)
        except (OSError, ValueError) as exc:
            raise StageFailed(f"ic: cannot read the sidecar {sidecar}: {exc}") from None
        self.record["scene"] = {k: scene.get(k) for k in ("test", "dim", "preset", "resolution", "geometry", "inject")
                                if scene.get(k) is not None}
        self.record["n_particles"] = scene.get("n_particles")
        return scene

    def run(self, parfile: Path, set_args: list) -> list[Path]:
        """`sphtest run` (on the built-in engine or ``--engine``); the snapshots to compare."""
        run_args = ["run", parfile, *set_args, "--quiet"]
        if self.options.engine:
            run_args += ["--engine", self.options.engine]
        elif self.external:
            run_args += suite_codes.run_arguments(self.options, self.case.name, self.threads)
        else:
            run_args += ["--threads", self.thread_arg]
        before = set(self.driver.snapshots(self.dir, IC_PREFIX))
        res = self.stage("run", sphtest_argv(*run_args), check=not self.external)
        if self.external:  # how the code's run ended is in its run record, not in the exit status
            from ..codes import external

            self.run_record = external.read_record(self.dir, IC_PREFIX)
            if self.run_record is None:
                raise StageFailed(res.error or "run: wrote no run record")
            if self.watch is not None:
                self.watch.write(f"{self.case.name}: {self.options.code}: {self.run_record['status']} "
                                 f"{self.run_record.get('reason', '')}".rstrip())
            suite_codes.apply_outcome(self.record, self.run_record)
        snaps = self.driver.snapshots(self.dir, IC_PREFIX)
        if not snaps:
            raise StageFailed("run: wrote no snapshots")
        which = self.case.compare.get("snapshots", "last")
        if which == "last":
            return [snaps[max(snaps)]]
        if which == "all":
            return [p for s, p in snaps.items() if s > 0 or s not in before]
        missing = [s for s in which if s not in snaps]
        if missing:
            raise StageFailed(f"compare: no snapshot for step {missing[0]} (have {', '.join(map(str, snaps))})")
        return [snaps[s] for s in which]

    def compare(self, chosen: list[Path], sidecar: Path) -> list[dict]:
        """`sphtest compare` of the chosen snapshots with the case's bounds; its records, judged into the case's."""
        case = self.case
        cmp_args = ["compare", *[p.name for p in chosen], "--ic", sidecar, "--json", "compare.json", "--quiet"]
        if case.compare.get("plot", True):
            cmp_args += ["--plot", "figures"]
        if case.compare.get("preset"):
            cmp_args += ["--preset", case.compare["preset"]]
        for key, value in self.bounds.items():
            cmp_args += ["--max", f"{key}={value:g}"]
        res = self.stage("compare", sphtest_argv(*cmp_args), ok_codes=(0, 1))   # 1: a bound failed
        if not (self.dir / "compare.json").is_file():
            raise StageFailed(res.error or "compare: wrote no compare.json")
        records = _read_json(self.dir / "compare.json")
        records = [records] if isinstance(records, dict) else records
        if not records:
            raise StageFailed("compare: no snapshot could be scored (all outside the exact solution's validity)")
        record = self.record
        record["records"] = records
        record["metrics"] = dict(records[-1].get("metrics", {}))
        record["metrics"]["time"] = records[-1].get("time")
        failures, not_judged = judge_records(records, self.bounds, case.preset_bounds)
        record["compare_verdict"] = "fail" if any(r.get("verdict") == "fail" for r in records) else "pass"
        record["failures"] = failures
        record["not_judged"] = not_judged
        record["failed"] = sorted({f["metric"] for f in failures})
        record["verdict"] = "fail" if failures else "pass"
        return records

    def scene_chain(self) -> None:
        """ic -> check -> run -> compare (-> analytic)."""
        self.produce()()

    def produce(self):
        """ic -> check -> run; returns the rest of the chain (compare, analytic) to call."""
        parfile, sidecar, sets = self.initial_conditions()
        scene = self.read_scene(sidecar)
        set_args = []
        for key, value in sets.items():
            set_args += ["--set", f"{key}={_set_value(value)}"]
        if self.case.check:
            self.stage("check", sphtest_argv("check", parfile, *set_args, "--json"))
        chosen = self.run(parfile, set_args)
        return lambda: self.score(chosen, sidecar, scene)

    def score(self, chosen: list[Path], sidecar: Path, scene: dict) -> None:
        """compare (-> analytic) of the run's chosen snapshots."""
        last = self.compare(chosen, sidecar)[-1]
        if self.case.analytic:
            t = last.get("header_time", last.get("time"))
            self.stage("analytic", sphtest_argv("analytic", scene.get("test"), "--time", repr(float(t)), "--ic",
                                                sidecar, "-o", "analytic.csv", "--plot",
                                                self.dir / "figures" / "analytic.png"))


def run_case(case: Case, case_dir, options: ChainOptions, watch=None) -> dict:
    """Run one case's chain in ``case_dir`` and return its record (also written to ``record.json``).

    The record: case, kind, scene, parameters, n_particles, metrics (of the last
    compared snapshot), records (every compared snapshot), bounds, verdict
    ("pass", "fail" or "error"), failed, error, stages {name: cost}, cost, files.
    ``watch`` (a ``sphtest.progress.Progress``) is told which stage runs, and for
    the run stage its step.
    """
    return start_case(case, case_dir, options, watch, scorer=None).result()


def start_case(case: Case, case_dir, options: ChainOptions, watch=None, scorer=None, on_done=None) -> Future:
    """``run_case`` up to its run; the rest (compare, analytic, the record) handed to the
    ``scorer`` executor when given, so that the next case's chain can start meanwhile.
    Returns the future of the record (done already without a scorer), which
    ``on_done(record)`` (if given) has seen before the future holds it."""
    chain = CaseRun(case, case_dir, options, watch)
    seen = on_done or (lambda record: record)

    def ended(error: str = "") -> Future:
        return _resolved(seen(chain.finish(error)))

    try:
        if case.kind == "glass":
            chain.glass()
            return ended()
        rest = chain.produce()
    except StageFailed as failed:
        return ended(str(failed))
    except suite_codes.RunEnded:  # not applicable, hang, crash: the verdict is set, the suite goes on
        return ended()

    def score_and_finish() -> dict:
        error = ""
        try:
            rest()
        except StageFailed as failed:
            error = str(failed)
        except suite_codes.RunEnded:
            pass
        return seen(chain.finish(error))

    return _resolved(score_and_finish()) if scorer is None else scorer.submit(score_and_finish)


def _resolved(value) -> Future:
    """A future that already holds ``value``."""
    done = Future()
    done.set_result(value)
    return done
