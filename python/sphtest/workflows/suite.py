"""Test suites: declarative TOML cases run as a chain of sphtest verbs, scored against bounds.

A case is relax -> ic -> check -> run -> compare -> analytic, each stage a
subprocess of the sphtest CLI (``python -m sphtest.cli VERB ...``) run in the
case's folder, so the chain depends only on the verbs' command lines. Each stage's
stdout/stderr go to ``<case>/logs/<stage>.out|.err``; its wall seconds, CPU seconds
and peak memory come from ``os.wait4`` on that one child (exact even when several
cases run at once). Glasses and ICs are cached by their recipe.

Suite file format (``python/sphtest/data/suites/*.toml``; see ``configs/suites/README.md``)::

    [suite]
    name = "smoke"
    description = "..."
    threads = 2            # engine threads per case (default: all cores / jobs)
    jobs = 1               # cases at once (jobs x threads cut to the cores unless both are given)

    [defaults]             # merged into every [[case]] (tables merge key by key)
    analytic = true

    [[case]]
    name = "sod-1d"
    ic = { test = "sod", preset = "ci" }      # options of `sphtest ic` (test: a problem's name)
    set = { nSteps = 50 }                     # parameter overrides for check and run
    bounds = { L1_rho = 0.02 }                # max |metric|, judged on every compared snapshot

    [[case]]
    name = "glass-2d"
    relax = { shape = [32, 32], box = [1, 1], steps = 50 }   # a glass case: bounds on its quality
    bounds = { density_noise = 0.004 }

    [[case]]
    name = "sod-1d-ladder"
    ic = { test = "sod", preset = "ladder-1d" }
    resolutions = [80, 160, 320]              # one case per resolution
    orders = { L1_rho = 0.5 }                 # min fitted convergence order over the ladder
"""
from __future__ import annotations

import contextlib
import copy
import csv
import hashlib
import io
import json
import os
import shutil
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field, replace
from importlib import resources
from pathlib import Path

from .. import __version__, problems
from .. import codes
from ..codes.watch import PRCTL, die_with_parent
from ..engine.threads import available_cores, fit_jobs
from ..io.files import read_text
from ..errors import UserError
from ..glass.quality import QUALITY_METRICS
from ..io import cache as cache_mod
from ..io.atomic import link_or_copy, write_text
from ..scoring.judge import judge
from . import suite_codes, suite_figures

try:  # Python 3.11+
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - older Pythons use the tomli backport
    import tomli as tomllib

# `sphtest ic` and `sphtest relax` options a case may set (TOML key -> flag is --key).
IC_OPTIONS = ("test", "preset", "dim", "resolution", "inject", "radius", "count", "energy", "seed")
RELAX_OPTIONS = ("shape", "box", "dim", "start", "velocity", "seed", "steps", "dt", "damper", "kernel", "nsmooth",
                 "gamma", "alpha", "beta", "temperature", "units", "isentrope_every", "stop_at", "tile")
CASE_KEYS = ("name", "description", "relax", "ic", "par", "sidecar", "set", "threads", "check", "analytic",
             "compare", "bounds", "preset_bounds", "resolutions", "orders", "timeout", "reference")
COMPARE_KEYS = ("preset", "snapshots", "plot")
# Files a cached IC consists of; the case folder gets them under the same prefix.
IC_PREFIX = "sim"
IC_SUFFIXES = (".tipsy", ".par", ".json")
COST_COLUMNS = ("wall_seconds", "cpu_seconds", "particle_steps", "density_interactions", "force_interactions",
                "neighbour_interactions", "peak_rss_mb", "steps", "engine_seconds", "seconds_per_update",
                "total_wall_seconds", "total_cpu_seconds")


# ----------------------------------------------------------------------------- cases

@dataclass
class Case:
    """One chain of stages with its bounds (see the module docstring for the TOML keys)."""

    name: str
    description: str = ""
    relax: dict | None = None
    ic: dict | None = None
    par: str | None = None          # a ready parameter file instead of `ic` (absolute path)
    sidecar: str | None = None      # its scene sidecar for compare (absolute path)
    set: dict = field(default_factory=dict)
    threads: int | None = None
    check: bool = True
    analytic: bool = False
    compare: dict = field(default_factory=dict)
    bounds: dict = field(default_factory=dict)
    preset_bounds: bool = False     # also fail on compare's own preset bounds
    group: str | None = None        # ladder this case belongs to
    orders: dict = field(default_factory=dict)
    timeout: float | None = None    # seconds per stage
    reference: str = ""             # what the scene's source (the thesis) shows and states, for the page

    @property
    def kind(self) -> str:
        return "glass" if self.relax is not None and self.ic is None and self.par is None else "scene"

    def parameters(self) -> dict:
        """Flat {name: value} of what this case sets: ic.* options, relax.* options, run parameters."""
        flat = {}
        for key, value in (self.ic or {}).items():
            flat[f"ic.{key}"] = value
        for key, value in (self.relax or {}).items():
            flat[f"relax.{key}"] = ",".join(map(str, value)) if isinstance(value, list) else value
        flat.update(self.set)
        return flat


@dataclass
class Suite:
    """A named list of cases with run settings.

    ``kind`` "chain" (the default): each case a chain of verbs judged against bounds;
    "stability": each case one of :mod:`sphtest.workflows.stability`'s, a scene with
    method variants judged by a detector.
    """

    name: str
    path: str
    description: str = ""
    threads: int | None = None
    jobs: int = 1
    cases: list = field(default_factory=list)
    kind: str = "chain"
    figures: list = field(default_factory=list)     # [[figure]] tables (suite_figures)


def _merge(base: dict, over: dict) -> dict:
    """``over`` on top of ``base``; nested tables merge key by key."""
    out = copy.deepcopy(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _expect_table(path, place, value):
    if not isinstance(value, dict):
        raise UserError(f"{path}: {place}: {value!r} is not a table; expected {place} = {{ name = value, ... }}")
    return value


def _check_numbers(path, place, table):
    for key, value in table.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)) or value < 0:
            raise UserError(f"{path}: {place}.{key}: {value!r} is not a number >= 0; expected e.g. {key} = 0.02")
    return {k: float(v) for k, v in table.items()}


def _check_bound_names(path, place, table: dict, ic: dict | None, relax: dict | None) -> None:
    """A bound must name a metric the case reports (a case from a ready ``par`` is checked by compare)."""
    if ic is not None:
        known, what = problems.get(ic["test"]).metrics, f"a {ic['test']} metric"
    elif relax is not None:
        known, what = QUALITY_METRICS, "a glass quality metric"
    else:
        return
    for key in ("bounds", "orders"):
        for name in table.get(key) or {}:
            if name not in known:
                raise UserError(f"{path}: {place}.{key}.{name}: not {what}; expected one of {', '.join(known)}")


def case_from_table(table: dict, path, place: str, base_dir: Path | None = None) -> Case:
    """A :class:`Case` from one TOML table, with one-line errors naming ``path`` and ``place``."""
    unknown = sorted(set(table) - set(CASE_KEYS))
    if unknown:
        raise UserError(f"{path}: {place}: unknown key {unknown[0]!r}; expected one of {', '.join(CASE_KEYS)}")
    name = table.get("name")
    if not isinstance(name, str) or not name or any(c in name for c in "/\\ ") or name.startswith("."):
        raise UserError(f"{path}: {place}.name: {name!r} is not a folder-safe name; expected e.g. name = \"sod-1d\"")
    place = f"{place} {name!r}"
    sources = [k for k in ("relax", "ic", "par") if table.get(k) is not None]
    if not sources:
        raise UserError(f"{path}: {place}: no relax, ic or par; expected ic = {{ test = \"sod\", preset = \"ci\" }}")
    if "ic" in table and "par" in table:
        raise UserError(f"{path}: {place}: both ic and par; expected one source of initial conditions")
    ic = table.get("ic")
    if ic is not None:
        _expect_table(path, f"{place}.ic", ic)
        bad = sorted(set(ic) - set(IC_OPTIONS))
        if bad:
            raise UserError(f"{path}: {place}.ic.{bad[0]}: unknown option; expected one of {', '.join(IC_OPTIONS)}")
        if ic.get("test") not in problems.names():
            raise UserError(f"{path}: {place}.ic.test: {ic.get('test')!r}; expected one of "
                            f"{', '.join(repr(n) for n in problems.names())}")
    relax = table.get("relax")
    if relax is not None:
        _expect_table(path, f"{place}.relax", relax)
        bad = sorted(set(relax) - set(RELAX_OPTIONS))
        if bad:
            raise UserError(f"{path}: {place}.relax.{bad[0]}: unknown option; expected one of {', '.join(RELAX_OPTIONS)}")
        if ic is not None or table.get("par") is not None:
            raise UserError(f"{path}: {place}: relax with ic/par; expected a glass case (relax only) "
                            "or an IC case (ic makes and caches its own glasses)")
    par = sidecar = None
    if table.get("par") is not None:
        base = base_dir or Path(".")
        par = str((base / table["par"]).resolve())
        if not table.get("sidecar"):
            raise UserError(f"{path}: {place}.par: no sidecar; expected sidecar = \"IC.json\" (the scene for compare)")
        sidecar = str((base / table["sidecar"]).resolve())
    compare = _expect_table(path, f"{place}.compare", table.get("compare", {}))
    bad = sorted(set(compare) - set(COMPARE_KEYS))
    if bad:
        raise UserError(f"{path}: {place}.compare.{bad[0]}: unknown option; expected one of {', '.join(COMPARE_KEYS)}")
    snaps = compare.get("snapshots", "last")
    if not (snaps in ("last", "all") or (isinstance(snaps, list) and all(isinstance(s, int) for s in snaps))):
        raise UserError(f"{path}: {place}.compare.snapshots: {snaps!r}; expected \"last\", \"all\" or a list of steps")
    _check_bound_names(path, place, table, ic, relax)
    reference = table.get("reference", "")
    if not isinstance(reference, str):
        raise UserError(f"{path}: {place}.reference: {reference!r}; expected a string (what the source states)")
    threads = table.get("threads")
    if threads is not None and (not isinstance(threads, int) or threads < 0):
        raise UserError(f"{path}: {place}.threads: {threads!r}; expected a whole number >= 0")
    return Case(
        name=name, description=str(table.get("description", "")), relax=relax, ic=ic, par=par, sidecar=sidecar,
        set=dict(_expect_table(path, f"{place}.set", table.get("set", {}))), threads=threads,
        check=bool(table.get("check", True)), analytic=bool(table.get("analytic", False)), compare=compare,
        bounds=_check_numbers(path, f"{place}.bounds", _expect_table(path, f"{place}.bounds", table.get("bounds", {}))),
        preset_bounds=bool(table.get("preset_bounds", False)),
        orders=_check_numbers(path, f"{place}.orders", _expect_table(path, f"{place}.orders", table.get("orders", {}))),
        timeout=table.get("timeout"), reference=reference,
    )


def _expand_ladder(table: dict, path, place) -> list[dict]:
    """A case with ``resolutions = [...]`` becomes one case per resolution, ``<name>-r<N>``."""
    ladder = table.get("resolutions")
    if ladder is None:
        return [table]
    if not isinstance(ladder, list) or not ladder or not all(isinstance(n, int) and n > 0 for n in ladder):
        raise UserError(f"{path}: {place}.resolutions: {ladder!r}; expected a list of whole numbers, e.g. [80, 160]")
    if table.get("ic") is None:
        raise UserError(f"{path}: {place}.resolutions: needs ic; expected ic = {{ test = ..., preset = ... }}")
    out = []
    for n in ladder:
        one = {k: v for k, v in table.items() if k != "resolutions"}
        one["ic"] = dict(one["ic"], resolution=n)
        one["name"] = f"{table.get('name')}-r{n}"
        one["_group"] = table.get("name")
        out.append(one)
    return out


def builtin_suites() -> dict[str, str]:
    """{name: description} of the suites shipped in ``sphtest/data/suites``."""
    out = {}
    for entry in resources.files("sphtest").joinpath("data", "suites").iterdir():
        if entry.name.endswith(".toml"):
            with contextlib.suppress(Exception):
                out[entry.name[:-5]] = tomllib.loads(entry.read_text()).get("suite", {}).get("description", "")
    return dict(sorted(out.items()))


def resolve_suite_path(name_or_path: str) -> Path:
    """A suite file: an existing path, else a built-in suite's name."""
    path = Path(name_or_path)
    if path.is_file():
        return path
    # A built-in name wins over a folder of that name (a results folder called "smoke").
    entry = resources.files("sphtest").joinpath("data", "suites", f"{name_or_path}.toml")
    if path.suffix != ".toml" and path.name == name_or_path and entry.is_file():
        return Path(str(entry))
    if path.suffix == ".toml" and path.exists():
        return path  # not a regular file: the reader says what it is
    if path.suffix == ".toml" or path.exists():
        raise UserError(f"{name_or_path}: no such suite file; expected a .toml file or a built-in suite name")
    if not entry.is_file():
        raise UserError(f"{name_or_path}: not a suite file or built-in suite; expected one of "
                        f"{', '.join(builtin_suites())} or FILE.toml")
    return Path(str(entry))


def load_suite(name_or_path: str) -> Suite:
    """Read a suite TOML file (or a built-in suite by name) into a :class:`Suite`."""
    path = resolve_suite_path(name_or_path)
    try:
        data = tomllib.loads(read_text(path, "a TOML suite file"))
    except tomllib.TOMLDecodeError as err:
        raise UserError(f"{path}: {err}; expected a TOML suite file") from None
    head = _expect_table(path, "[suite]", data.get("suite", {}))
    defaults = _expect_table(path, "[defaults]", data.get("defaults", {}))
    unknown = sorted(set(data) - {"suite", "defaults", "case", "figure"})
    if unknown:
        raise UserError(f"{path}: [{unknown[0]}]: unknown table; expected [suite], [defaults], [[case]], [[figure]]")
    tables = data.get("case", [])
    if not isinstance(tables, list) or not tables:
        raise UserError(f"{path}: [[case]]: no cases; expected at least one [[case]] table")
    kind = head.get("kind", "chain")
    if kind == "stability":
        from . import stability
        cases = stability.cases_from_tables(path, tables)
    elif kind == "chain":
        cases = _chain_cases(path, tables, defaults)
    else:
        raise UserError(f"{path}: [suite].kind: {kind!r}; expected \"chain\" (the default) or \"stability\"")
    names = [c.name for c in cases]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise UserError(f"{path}: [[case]] {dupes[0]!r}: name used twice; expected unique case names")
    jobs = head.get("jobs", 1)
    if not isinstance(jobs, int) or jobs < 1:
        raise UserError(f"{path}: [suite].jobs: {jobs!r}; expected a whole number >= 1")
    figures = suite_figures.figures_from_tables(path, data.get("figure", []), names)
    return Suite(name=str(head.get("name", path.stem)), path=str(path), description=str(head.get("description", "")),
                 threads=head.get("threads"), jobs=jobs, cases=cases, kind=kind, figures=figures)


def _chain_cases(path: Path, tables: list, defaults: dict) -> list[Case]:
    cases = []
    for i, table in enumerate(tables):
        place = f"[[case]] #{i + 1}"
        for one in _expand_ladder(_merge(defaults, table), path, place):
            group = one.pop("_group", None)
            case = case_from_table(one, path, place, base_dir=path.parent)
            case.group = group
            cases.append(case)
    return cases


# ----------------------------------------------------------------------------- stages

@dataclass
class StageResult:
    """What one stage cost and how it ended."""

    name: str
    argv: list
    returncode: int
    wall_seconds: float
    cpu_seconds: float
    max_rss_mb: float
    cached: bool = False
    error: str = ""

    @property
    def ok(self) -> bool:
        return self.returncode == 0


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


def _child_env(threads: int = 0) -> dict:
    """A stage's environment: this very sphtest first on PYTHONPATH (cwd changes), OpenMP held to ``threads``."""
    env = os.environ.copy()
    if threads:  # verbs without --threads (ic) would otherwise take every core
        env["OMP_NUM_THREADS"] = str(threads)
    package_root = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = os.pathsep.join([package_root] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    return env


def _last_line(path: Path) -> str:
    with contextlib.suppress(OSError):
        lines = [ln.strip() for ln in path.read_text(errors="replace").splitlines() if ln.strip()]
        if lines:
            return lines[-1][:400]
    return ""


def sphtest_argv(*args) -> list[str]:
    """The command line of one sphtest verb run by this Python."""
    return [sys.executable, "-m", "sphtest.cli", *map(str, args)]


def run_stage(name: str, argv: list, cwd: Path, log_dir: Path, timeout: float | None = None,
              threads: int = 0) -> StageResult:
    """Run ``argv`` in ``cwd`` with stdout/stderr in ``log_dir/<name>.out|.err``; measure it.

    Wall time is the elapsed time; CPU seconds (user + system) and peak resident
    memory are this child's own (``os.wait4``), including its waited-for children.
    The child is killed if this process dies (Linux), so a killed sweep leaves no
    orphan writing into a point folder.
    """
    log_dir.mkdir(parents=True, exist_ok=True)
    out_path, err_path = log_dir / f"{name}.out", log_dir / f"{name}.err"
    start = time.perf_counter()
    with open(out_path, "wb") as out, open(err_path, "wb") as err:
        try:
            proc = subprocess.Popen(argv, cwd=cwd, stdout=out, stderr=err, stdin=subprocess.DEVNULL,
                                    env=_child_env(threads), preexec_fn=die_with_parent if PRCTL else None)
        except OSError as exc:
            return StageResult(name, list(argv), 127, 0.0, 0.0, 0.0, error=f"{name}: cannot start: {exc}")
        timer = None
        if timeout:
            timer = threading.Timer(timeout, proc.kill)
            timer.start()
        try:
            _, status, usage = os.wait4(proc.pid, 0)
        finally:
            if timer:
                timer.cancel()
        proc.returncode = code = os.waitstatus_to_exitcode(status)
    wall = time.perf_counter() - start
    result = StageResult(name, list(argv), code, wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024.0)
    if code != 0:
        if code < 0 and timeout and wall >= timeout:
            result.error = f"{name}: killed after the {timeout:g} s timeout"
        else:
            result.error = f"{name}: exit {code}: {_last_line(err_path) or _last_line(out_path) or 'no message'}"
    return result


# ----------------------------------------------------------------------------- cache

def recipe_key(kind: str, recipe: dict) -> str:
    """A short stable hash of a recipe (and the sphtest version that makes it)."""
    text = json.dumps({"kind": kind, "recipe": recipe, "version": __version__}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def cached_build(cache: Path, kind: str, recipe: dict, files: list[str], build, case_dir: Path) -> tuple[bool, StageResult | None]:
    """Put ``files`` made by ``build(folder)`` into ``case_dir``, from the cache when the recipe is there.

    ``build(folder) -> StageResult`` writes the files into ``folder``; a failed build
    leaves nothing in the cache. Returns (was cached, the build's result or None).
    """
    entry = cache / kind / recipe_key(kind, recipe)
    with cache_mod.locked(entry.with_suffix(".lock")):
        hit = all((entry / f).is_file() for f in files)
        result = None
        if not hit:
            tmp = entry.with_name(entry.name + f".tmp{os.getpid()}-{threading.get_ident()}")
            shutil.rmtree(tmp, ignore_errors=True)
            tmp.mkdir(parents=True)
            result = build(tmp)
            for f in tmp.iterdir():  # the build's logs go with the case that ran it
                if f.suffix in (".out", ".err"):
                    shutil.copy2(f, case_dir / "logs" / f.name)
            if not result.ok or not all((tmp / f).is_file() for f in files):
                if result.ok:
                    result.returncode, result.error = 1, f"{result.name}: did not write {', '.join(files)}"
                shutil.rmtree(tmp, ignore_errors=True)
                return False, result
            write_text(tmp / "recipe.json", json.dumps({"kind": kind, "recipe": recipe, "version": __version__},
                                                        indent=1, default=str))
            shutil.rmtree(entry, ignore_errors=True)
            os.replace(tmp, entry)
        for f in files:
            link_or_copy(entry / f, case_dir / f)
        for extra in entry.iterdir():  # figures made with the files (relax writes PNGs)
            if extra.suffix == ".png" or extra.name.endswith("_history.csv"):
                link_or_copy(extra, case_dir / extra.name)
    return hit, result


# ----------------------------------------------------------------------------- one case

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
        parfile, sidecar, sets = self.initial_conditions()
        scene = self.read_scene(sidecar)
        set_args = []
        for key, value in sets.items():
            set_args += ["--set", f"{key}={_set_value(value)}"]
        if self.case.check:
            self.stage("check", sphtest_argv("check", parfile, *set_args, "--json"))
        last = self.compare(self.run(parfile, set_args), sidecar)[-1]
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
    chain = CaseRun(case, case_dir, options, watch)
    try:
        chain.glass() if case.kind == "glass" else chain.scene_chain()
    except StageFailed as failed:
        return chain.finish(str(failed))
    except suite_codes.RunEnded:  # not applicable, hang, crash: the verdict is set, the suite goes on
        pass
    return chain.finish()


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

    def one(case: Case) -> dict:
        rec = run_case(case, out_dir / case.name, options, watch)
        rec["orders"] = case.orders
        if watch is not None:
            watch.write(case_line(rec))
            watch.update(1)
        return rec

    if jobs == 1:
        records = [one(c) for c in cases]
    else:
        with ThreadPoolExecutor(max_workers=jobs) as pool:
            records = list(pool.map(one, cases))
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
    write_text(out_dir / "summary.json", json.dumps(summary, indent=1, default=str))
    write_results_csv(out_dir / "results.csv", records)
    roles = {"parameters": list(dict.fromkeys(k for r in records for k in r.get("parameters", {}))),
             "metrics": sorted({k for r in records for k in r.get("metrics", {})}), "cost": list(COST_COLUMNS)}
    write_text(out_dir / "results.json", json.dumps({"suite": suite.name, "columns": roles}, indent=1))
    text = summary_table(records, orders)
    write_text(out_dir / "summary.txt", text)
    write_index(out_dir, summary, text)
    return summary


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
    from ..scoring.plots import metric_unit
    from . import report_html as h

    rows = []
    for rec in summary["cases"]:
        scene = rec.get("scene", {})
        failed = set(rec.get("failed", []))
        bounded = [f"{'FAIL ' if name in failed else ''}{name} = {h.format_cell(rec.get('metrics', {}).get(name))}"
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
    sections = [("Summary", [h.text(f"{summary['description']}  Verdict: {summary['verdict'].upper()}, "
                                    f"{summary['wall_seconds']:.1f} s, engine {summary['engine']}, "
                                    f"code {summary.get('code', 'sphtest')}."),
                             h.table(rows, status_column="verdict"),
                             h.text(table_text, pre=True, folded="the same as printed (plain text)"),
                             h.links([out_dir / "summary.json", out_dir / "results.csv"], out_dir)])]
    if summary.get("orders"):
        sections.append(("Convergence", [h.table(summary["orders"], status_column="verdict")]))
    if summary.get("figures"):
        sections.append(("Across cases", suite_figures.page_blocks(out_dir, summary)))
    for rec in summary["cases"]:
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
        sections.append((f"{rec['case']}: {rec['verdict']}", blocks))
    return h.write_page(out_dir / "index.html", f"sphtest suite {summary['suite']}", sections)
