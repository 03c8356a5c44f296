"""Suite files: the case model and the TOML reader that checks every key.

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
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from .. import problems
from ..errors import UserError
from ..glass.quality import QUALITY_METRICS
from ..io.files import read_text
from . import suite_figures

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


def _known_options(path, place, table, allowed) -> dict:
    """``table``, refused unless it is a table of options in ``allowed``."""
    _expect_table(path, place, table)
    bad = sorted(set(table) - set(allowed))
    if bad:
        raise UserError(f"{path}: {place}.{bad[0]}: unknown option; expected one of {', '.join(allowed)}")
    return table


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
    ic, relax = _checked_sources(table, path, place)
    par = sidecar = None
    if table.get("par") is not None:
        base = base_dir or Path(".")
        par = str((base / table["par"]).resolve())
        if not table.get("sidecar"):
            raise UserError(f"{path}: {place}.par: no sidecar; expected sidecar = \"IC.json\" (the scene for compare)")
        sidecar = str((base / table["sidecar"]).resolve())
    compare = _checked_compare(table, path, place)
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


def _checked_sources(table: dict, path, place: str) -> tuple[dict | None, dict | None]:
    """(ic, relax) of a case table: exactly one source of particles (relax, ic or par), its options known."""
    sources = [k for k in ("relax", "ic", "par") if table.get(k) is not None]
    if not sources:
        raise UserError(f"{path}: {place}: no relax, ic or par; expected ic = {{ test = \"sod\", preset = \"ci\" }}")
    if "ic" in table and "par" in table:
        raise UserError(f"{path}: {place}: both ic and par; expected one source of initial conditions")
    ic = table.get("ic")
    if ic is not None:
        _known_options(path, f"{place}.ic", ic, IC_OPTIONS)
        if ic.get("test") not in problems.names():
            raise UserError(f"{path}: {place}.ic.test: {ic.get('test')!r}; expected one of "
                            f"{', '.join(repr(n) for n in problems.names())}")
    relax = table.get("relax")
    if relax is not None:
        _known_options(path, f"{place}.relax", relax, RELAX_OPTIONS)
        if ic is not None or table.get("par") is not None:
            raise UserError(f"{path}: {place}: relax with ic/par; expected a glass case (relax only) "
                            "or an IC case (ic makes and caches its own glasses)")
    return ic, relax


def _checked_compare(table: dict, path, place: str) -> dict:
    """The case's compare options: known keys, snapshots "last", "all" or a list of steps."""
    compare = _known_options(path, f"{place}.compare", table.get("compare", {}), COMPARE_KEYS)
    snaps = compare.get("snapshots", "last")
    if not (snaps in ("last", "all") or (isinstance(snaps, list) and all(isinstance(s, int) for s in snaps))):
        raise UserError(f"{path}: {place}.compare.snapshots: {snaps!r}; expected \"last\", \"all\" or a list of steps")
    return compare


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
