"""pkdgrav3 parameter files: read, validate and write them as pkdgrav3 does.

A pkdgrav3 parameter file is a Python script. sphtest reads it with the safe
interpreter in :mod:`sphtest.io.safe_eval` (it is never executed), then checks the
result as pkdgrav3 does:

- every public global (not starting with ``_``; modules and imported enums aside)
  must be a parameter of the dialect, otherwise an error names the nearest valid one;
- types come from the defaults of pkdgrav3's ``parameters.toml``: int and bool
  parameters take int or float (a float is truncated), float parameters take int or
  float, strings must be ``str``, list parameters (3.3) take a list or a scalar;
- the command line wins over the file (``-n 0``, ``-n0``, ``-o name``,
  ``+GasIsentropic`` / ``-GasIsentropic``, and sphtest's ``--set name=value``).

Two dialects: ``"2023"`` (pkdgrav3 of June 2023, the thesis's: ``bDoGas``,
``bNewSPH``, ``dxPeriod``...) and ``"3.3"`` (2024: ``hydro_model``, list ``dPeriod``).
The dialect is recognised from the names a file uses, or forced.

``values`` are exactly file + defaults + command line; pkdgrav3's derived settings
(``dPeriod`` filling unset ``d{x,y,z}Period``, ``bDoGas`` following the solver) are
applied by :func:`box_lengths` and :func:`hydro_solver`, not written into ``values``.

sphtest adds a few parameters of its own (:data:`SPHTEST_PARAMETERS`, from the table
in :mod:`sphtest.engine.parameters`); a file that sets any of them is "sphtest-only":
pkdgrav3 would reject it.
"""
from __future__ import annotations

import difflib
import functools
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Callable

try:
    import tomllib
except ImportError:  # Python < 3.11
    import tomli as tomllib

from . import atomic, files
from ..engine.parameters import domains, sphtest_parameters
from ..errors import UserError
from .safe_eval import MAX_SOURCE_CHARS, Symbol, evaluate_expression, evaluate_module, short_repr

DIALECTS = {"2023": "parameters-2023-06.toml", "3.3": "parameters-3.3.toml"}
DEFAULT_DIALECT = "2023"
SOURCES = ("file", "default", "command line")


@dataclass(frozen=True)
class ExtraParameter:
    """One of sphtest's own parameters (pkdgrav3 does not know it)."""

    default: object
    help: str
    valid: Callable[[object], bool] | None = None
    expected: str = ""


# sphtest's own parameters (its engine reads them, pkdgrav3 would reject them), from the
# one parameter table: add new ones there. The type is the default's, as for pkdgrav3's table.
SPHTEST_PARAMETERS: dict[str, ExtraParameter] = {
    s.parameter: ExtraParameter(s.default, s.help, s.valid, s.expected) for s in sphtest_parameters()}
SPHTEST_SECTION = "sphtest (not pkdgrav3)"


@dataclass(frozen=True)
class ParameterSpec:
    """One parameter: its type (from the default), default, flag and section."""

    name: str
    kind: str            # "bool" | "int" | "float" | "str" | "list" | "enum"
    default: object
    flag: str | None
    section: str
    help: str = ""
    item: str | None = None      # element kind of a list
    enum: str | None = None      # enum class name (HYDRO_MODEL)
    members: tuple = ()          # ((name, value), ...) of the enum
    sphtest: bool = False
    valid: Callable[[object], bool] | None = None
    expected: str = ""


@dataclass(frozen=True)
class Dialect:
    name: str
    specs: dict           # name -> ParameterSpec (pkdgrav3's and sphtest's)
    flags: dict           # command-line flag -> name
    enums: dict           # enum class name -> {member: value}
    sections: tuple       # section names in table order


def _kind_of(value) -> str:
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int):
        return "int"
    if isinstance(value, float):
        return "float"
    if isinstance(value, str):
        return "str"
    if isinstance(value, list):
        return "list"
    raise TypeError(f"unsupported default {value!r}")


def _walk_table(table: dict, section: str, out: list):
    """Collect (section, name, entry) from pkdgrav3's TOML; entries may sit in subsections."""
    for key, entry in table.items():
        if not isinstance(entry, dict):
            continue
        if "default" in entry:
            out.append((section, key, entry))
        else:
            _walk_table(entry, section, out)


@functools.lru_cache(maxsize=None)
def dialect_table(dialect: str) -> Dialect:
    """The parameter table of a dialect (parsed once, from the package's copy of pkdgrav3's TOML)."""
    if dialect not in DIALECTS:
        raise UserError(f"dialect {dialect!r} is unknown; expected one of {', '.join(DIALECTS)}")
    text = (resources.files("sphtest").joinpath("data").joinpath("pkdgrav3")
            .joinpath(DIALECTS[dialect]).read_text("utf-8"))
    entries: list = []
    sections = []
    for section, table in tomllib.loads(text).items():
        sections.append(section)
        _walk_table(table, section, entries)
    specs, flags, enums = {}, {}, {}
    for section, name, entry in entries:
        default = entry["default"]
        kind = _kind_of(default)
        item = None
        if kind == "list":
            item = _kind_of(default[0]) if default else "int"
        enum, members = None, ()
        if "enum" in entry:
            enum = entry.get("name") or name.upper()   # hydro_model -> HYDRO_MODEL
            members = tuple(entry["enum"].items())
            enums[enum] = dict(members)
            kind = "enum"
            default = Symbol(enum, next(k for k, v in members if v == default), default)
        specs[name] = ParameterSpec(name, kind, default, entry.get("flag"), section,
                                    entry.get("help", ""), item, enum, members)
        if entry.get("flag"):
            flags[entry["flag"]] = name
    sections.append(SPHTEST_SECTION)
    for name, extra in SPHTEST_PARAMETERS.items():
        if name in specs:
            raise RuntimeError(f"sphtest parameter {name} shadows a pkdgrav3 parameter")
        specs[name] = ParameterSpec(name, _kind_of(extra.default), extra.default, None, SPHTEST_SECTION,
                                    extra.help, sphtest=True, valid=extra.valid, expected=extra.expected)
    return Dialect(dialect, specs, flags, enums, tuple(sections))


def _all_enums() -> dict:
    enums = {}
    for name in DIALECTS:
        enums.update(dialect_table(name).enums)
    return enums


def _pkdgrav_names(dialect: str) -> set:
    return {n for n, s in dialect_table(dialect).specs.items() if not s.sphtest}


# -- types ------------------------------------------------------------------------------

_EXPECTED = {"bool": "a bool (0/1 or True/False)", "int": "an int", "float": "a float", "str": "a str"}
_INT64 = 1 << 63   # pkdgrav3 keeps its int parameters in C ints of at most 64 bits (signed or not)


def _expected(spec: ParameterSpec) -> str:
    if spec.kind == "list":
        if len(spec.default) == 3:
            return f"{_EXPECTED[spec.item]} or a list of 3 of them"
        return f"{_EXPECTED[spec.item]} or a list of them"
    if spec.kind == "enum":
        return "one of " + ", ".join(f"{spec.enum}.{k}" for k, _ in spec.members)
    return _EXPECTED[spec.kind]


def _scalar(kind: str, value):
    """Convert as pkdgrav3 does; ValueError if the type does not fit."""
    if kind == "str":
        if isinstance(value, str):
            return value
    elif isinstance(value, (bool, int, float)) and not (isinstance(value, float) and not math.isfinite(value) and kind != "float"):
        if kind == "bool":
            return bool(int(value))
        if kind == "int":
            number = int(value)
            if not -_INT64 <= number < 2 * _INT64:
                raise ValueError(kind)
            return number
        if kind == "float":
            return float(value)
    raise ValueError(kind)


def coerce(spec: ParameterSpec, value):
    """``value`` converted to the parameter's type; ValueError if it does not fit."""
    if spec.kind == "enum":
        if isinstance(value, Symbol) and value.enum == spec.enum:
            return value
        if isinstance(value, int) and not isinstance(value, (bool, Symbol)):
            for key, number in spec.members:
                if number == value:
                    return Symbol(spec.enum, key, number)
        raise ValueError(spec.kind)
    if spec.kind == "list":
        if isinstance(value, (list, tuple)):
            if len(spec.default) == 3 and len(value) != 3:   # dPeriod, hLCP: a 3-vector
                raise ValueError(spec.kind)
            return [_scalar(spec.item, v) for v in value]
        # pkdgrav3 accepts a scalar for a list: dPeriod = 2 is a cube, nSteps = 10 one stage.
        count = len(spec.default) if len(spec.default) > 1 else 1
        return [_scalar(spec.item, value)] * count
    converted = _scalar(spec.kind, value)
    if spec.valid is not None and not spec.valid(converted):
        raise ValueError(spec.kind)
    return converted


def _coerce_or_fail(spec: ParameterSpec, value, where: str):
    try:
        return coerce(spec, value)
    except (ValueError, OverflowError):
        if isinstance(value, int) and (spec.kind == "int" or spec.item == "int") \
                and not -_INT64 <= value < 2 * _INT64:
            expected = "an int within 64 bits"
        else:
            expected = spec.expected if spec.valid is not None and _fits_type(spec, value) else _expected(spec)
        raise UserError(f"{where}: parameter '{spec.name}' must be {expected}; got {short_repr(value)}") from None


def _fits_type(spec, value) -> bool:
    try:
        _scalar(spec.kind, value)
        return True
    except (ValueError, OverflowError):
        return False


def _suggest(name: str, candidates) -> str:
    best = difflib.get_close_matches(name, list(candidates), n=1)
    return f"; did you mean '{best[0]}'?" if best else ""


def _unknown(name: str, dialect: str, where: str) -> UserError:
    table = dialect_table(dialect)
    for other in DIALECTS:
        if other != dialect and name in _pkdgrav_names(other):
            return UserError(f"{where}: unknown parameter '{name}': it is a pkdgrav3 {other} parameter, "
                             f"not {dialect}{_suggest(name, table.specs) or f'; expected {dialect} names only'}")
    hint = _suggest(name, table.specs) or (
        f"; expected a pkdgrav3 {dialect} parameter (name helper variables with a leading '_', "
        "or 'del' them, as pkdgrav3 requires)")
    return UserError(f"{where}: unknown parameter '{name}'{hint}")


# -- the result -------------------------------------------------------------------------

@dataclass
class Parameters:
    """A parameter file as pkdgrav3 would use it.

    ``values`` holds every parameter of the dialect (file, then defaults, command line
    on top), ``sources[name]`` says which of "file", "default", "command line" gave it,
    ``lines[name]`` the file line that set it.
    """

    path: Path | None
    dialect: str
    values: dict
    sources: dict
    lines: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)
    name: str = ""       # how messages name the file (the path, or loads()'s name)

    def __getitem__(self, name: str):
        return self.values[name]

    def __contains__(self, name: str) -> bool:
        return name in self.values

    def get(self, name: str, default=None):
        return self.values.get(name, default)

    def explicit(self) -> dict:
        """The parameters the file or the command line set (not the defaults)."""
        return {n: v for n, v in self.values.items() if self.sources.get(n) != "default"}

    def is_sphtest_only(self) -> bool:
        """True if sphtest's own parameters are set, so pkdgrav3 would reject the file."""
        return any(n in SPHTEST_PARAMETERS for n in self.explicit())

    def label(self) -> str:
        return self.name or (str(self.path) if self.path is not None else "<parameters>")

    def where(self, name: str) -> str:
        """Where a value came from, for messages: ``FILE:LINE``, "command line" or the default."""
        source = self.sources.get(name)
        label = self.label()
        if source == "command line":
            return "command line"
        if source == "file" and name in self.lines:
            return f"{label}:{self.lines[name]}"
        return f"{label}: {name} not set (default)"


def defaults(dialect: str = DEFAULT_DIALECT) -> dict:
    """Every parameter of the dialect (and sphtest's own) at its default."""
    return {name: (list(spec.default) if isinstance(spec.default, list) else spec.default)
            for name, spec in dialect_table(dialect).specs.items()}


# -- dialect recognition ----------------------------------------------------------------

def _detect_dialect(names: dict, label: str) -> str:
    """The dialect a set of names belongs to: ``names`` maps name -> line."""
    only = {}
    for dialect in DIALECTS:
        others = set().union(*(_pkdgrav_names(d) for d in DIALECTS if d != dialect))
        only[dialect] = sorted((line, n) for n, line in names.items() if n in _pkdgrav_names(dialect) - others)
    used = [d for d in DIALECTS if only[d]]
    if len(used) > 1:
        (line_a, a), (line_b, b) = only[used[0]][0], only[used[1]][0]
        raise UserError(f"{label}:{line_b}: '{b}' is a pkdgrav3 {used[1]} parameter but '{a}' "
                        f"(line {line_a}) is {used[0]}-only; expected names of one dialect "
                        "(or force one with --dialect)")
    return used[0] if used else DEFAULT_DIALECT


# -- command line -----------------------------------------------------------------------

def _parse_value(spec: ParameterSpec, text: str, where: str, enums: dict):
    """A command-line value: a Python literal through the safe evaluator, else the raw text."""
    if spec.kind == "str":
        try:
            value = evaluate_expression(text, where, enums)
        except UserError:
            value = text
        return value if isinstance(value, str) else text
    try:
        value = evaluate_expression(text, where, enums)
    except UserError:
        value = text
    return _coerce_or_fail(spec, value, where)


def parse_overrides(tokens, dialect=DEFAULT_DIALECT) -> dict:
    """pkdgrav3-style command-line overrides -> ``{name: value}``.

    Accepts ``-FLAG VALUE``, ``-FLAG=VALUE``, ``-nVALUE`` for one-letter flags,
    ``+FLAG`` / ``-FLAG`` for booleans (true / false), and ``--set NAME=VALUE``
    (also ``--set=NAME=VALUE``). Flags are the ``flag=`` entries of pkdgrav3's table.
    """
    table = dialect_table(dialect or DEFAULT_DIALECT)
    out: dict = {}
    tokens = list(tokens)
    i = 0
    while i < len(tokens):
        token = tokens[i]
        i += 1
        if token == "--set" or token.startswith("--set="):
            if token == "--set":
                if i >= len(tokens):
                    raise UserError("command line: --set needs NAME=VALUE; expected e.g. --set nSteps=0")
                assignment = tokens[i]
                i += 1
            else:
                assignment = token[len("--set="):]
            name, value = _set_assignment(table, assignment)
            out[name] = value
            continue
        if len(token) < 2 or token[0] not in "+-" or token.startswith("--"):
            raise UserError(f"command line: unexpected argument '{token}'; expected pkdgrav3 flags "
                            "(-n 0, +GasIsentropic) or --set NAME=VALUE")
        i = _flag(table, tokens, i, token, out)
    return out


def _set_assignment(table: Dialect, assignment: str) -> tuple:
    """``--set NAME=VALUE``: (name, value)."""
    name, eq, text = assignment.partition("=")
    name = name.strip()
    where = f"command line: --set {assignment}"
    if not eq or not name:
        raise UserError(f"{where}: expected NAME=VALUE")
    if name not in table.specs:
        raise _unknown(name, table.name, "command line: --set")
    return name, _parse_value(table.specs[name], text.strip(), where, table.enums)


def _flag(table: Dialect, tokens: list, i: int, token: str, out: dict) -> int:
    """One pkdgrav3 flag ``token`` (its value may be ``tokens[i]``) into ``out``; returns the next index."""
    enums = table.enums
    sign, body = token[0], token[1:]
    inline = None
    name = table.flags.get(body)
    if name is None and "=" in body:
        body, inline = body.split("=", 1)
        name = table.flags.get(body)
    if name is None and sign == "-" and inline is None and body[0] in table.flags \
            and table.specs[table.flags[body[0]]].kind != "bool":
        # -n0, as argparse reads it; but -nSmoth is a typo, not nSteps = "Smoth"
        short = table.flags[body[0]]
        try:
            out[short] = _parse_value(table.specs[short], body[1:], f"command line: {token}", enums)
            return i
        except UserError:
            pass
    if name is None:
        candidates = [sign + f for f, n in table.flags.items() if sign == "-" or table.specs[n].kind == "bool"]
        raise UserError(f"command line: unknown option '{sign}{body}'{_suggest(sign + body, candidates)}")
    spec = table.specs[name]
    where = f"command line: {token}"
    if spec.kind == "bool" and inline is None:
        out[name] = sign == "+"
        return i
    if sign == "+":
        raise UserError(f"{where}: '+{body}' is for bool parameters; '{name}' is not a bool, "
                        f"expected -{body} VALUE")
    if inline is None:
        if i >= len(tokens):
            raise UserError(f"{where}: -{body} needs a value for '{name}'")
        inline = tokens[i]
        where = f"command line: {token} {inline}"
        i += 1
    out[name] = _parse_value(spec, inline, where, enums)
    return i


# -- validation -------------------------------------------------------------------------

def _check_contradictions(params: Parameters) -> None:
    values, where = params.values, params.where

    def on(name):
        return name in values and bool(values[name])

    if on("bGasOnTheFlyPrediction") and on("bGasConsistentPrediction"):
        raise UserError(f"{where('bGasOnTheFlyPrediction')}: bGasOnTheFlyPrediction = 1 contradicts "
                        f"bGasConsistentPrediction = 1 ({where('bGasConsistentPrediction')}); expected at most "
                        "one prediction mode (pkdgrav3's docs call them incompatible)")
    if params.dialect == "2023":
        if on("bNewSPH") and on("bMeshlessHydro"):
            raise UserError(f"{where('bNewSPH')}: bNewSPH = 1 contradicts bMeshlessHydro = 1 "
                            f"({where('bMeshlessHydro')}); expected one hydro solver")
        if on("bDoGas") and params.sources.get("bDoGas") != "default" \
                and not (on("bNewSPH") or on("bMeshlessHydro")):
            raise UserError(f"{where('bDoGas')}: bDoGas = 1 but neither bNewSPH nor bMeshlessHydro is set; "
                            "expected bNewSPH = 1 (SPH) or bMeshlessHydro = 1")
    elif getattr(values.get("hydro_model"), "name", "NONE") == "SPH" and on("bMeshlessHydro"):
        raise UserError(f"{where('hydro_model')}: hydro_model = HYDRO_MODEL.SPH contradicts bMeshlessHydro = 1 "
                        f"({where('bMeshlessHydro')}); expected one hydro solver")


def _check_values(params: Parameters) -> None:
    """The domain of every parameter a run reads (the table's), on its effective value: the file's,
    the command line's or the default (each entry of a 3.3 list)."""
    for setting in domains():
        name = setting.parameter
        if name not in params.values:
            continue  # not of this dialect
        value = params.values[name]
        for item in value if isinstance(value, list) else [value]:
            if not setting.valid(item):
                raise UserError(f"{params.where(name)}: parameter '{name}' must be {setting.expected}; "
                                f"got {short_repr(item)}")


def _warnings(params: Parameters, require_infile: bool) -> list:
    label = params.label()
    notes = []
    if not params.values.get("achInFile"):
        message = (f"{label}: achInFile is not set; expected the initial-condition file "
                   "(achInFile = \"ic.tipsy\", or -I ic.tipsy on the command line)")
        if require_infile:
            raise UserError(message)
        notes.append(message)
    if params.values.get("bGasOnTheFlyPrediction") and params.values.get("bGasInterfaceCorrection"):
        notes.append(f"{params.where('bGasOnTheFlyPrediction')}: bGasOnTheFlyPrediction is switched off "
                     "by pkdgrav3 because bGasInterfaceCorrection is set")
    extras = [n for n in params.explicit() if n in SPHTEST_PARAMETERS]
    if extras:
        notes.append(f"{label}: sphtest-only: sets sphtest parameters ({', '.join(extras)}) "
                     "that pkdgrav3 does not know; pkdgrav3 would reject them")
    return notes


def _build(text: str, label: str, path, dialect, overrides, require_infile, strict) -> Parameters:
    module = evaluate_module(text, label, _all_enums())
    chosen = dialect or _detect_dialect(module.lines, label)
    table = dialect_table(chosen)
    file_values, warnings = {}, []
    for name in sorted(module.values, key=module.lines.get):
        where = f"{label}:{module.lines[name]}"
        if name not in table.specs:
            error = _unknown(name, chosen, where)
            if strict:
                raise error
            warnings.append(f"{error} (ignored)")
            continue
        file_values[name] = _coerce_or_fail(table.specs[name], module.values[name], where)
    if overrides is None:
        command_line = {}
    elif isinstance(overrides, dict):
        command_line = {}
        for name, value in overrides.items():
            if name not in table.specs:
                raise _unknown(name, chosen, "command line")
            command_line[name] = _coerce_or_fail(table.specs[name], value, f"command line: {name}")
    else:
        command_line = parse_overrides(overrides, chosen)
    values = defaults(chosen)
    sources = dict.fromkeys(values, "default")
    for layer, source in ((file_values, "file"), (command_line, "command line")):
        values.update(layer)
        sources.update(dict.fromkeys(layer, source))
    lines = {n: module.lines[n] for n in file_values}
    params = Parameters(path, chosen, values, sources, lines, warnings, label)
    _check_contradictions(params)
    _check_values(params)
    params.warnings.extend(_warnings(params, require_infile))
    return params


def loads(text: str, name: str = "<string>", dialect: str | None = None, overrides=None, *,
          require_infile: bool = False, strict: bool = True) -> Parameters:
    """Read parameter-file text (never executing it); see :func:`load`."""
    if dialect is not None and dialect not in DIALECTS:
        raise UserError(f"{name}: dialect {dialect!r} is unknown; expected one of {', '.join(DIALECTS)}")
    return _build(text, name, None, dialect, overrides, require_infile, strict)


def load(path, dialect: str | None = None, overrides=None, *, require_infile: bool = False,
         strict: bool = True) -> Parameters:
    """Read and validate a pkdgrav3 parameter file, as pkdgrav3 would use it.

    ``dialect`` "2023" or "3.3" forces the dialect (else recognised from the names).
    ``overrides`` is a list of command-line tokens (``["-n", "0", "+GasIsentropic"]``)
    or a ``{name: value}`` dict; they beat the file. ``require_infile`` makes a
    missing ``achInFile`` an error (else a warning). ``strict=False`` turns unknown
    names into warnings instead of errors. Raises :class:`UserError` with
    ``FILE:LINE`` on anything wrong.
    """
    path = Path(path)
    data = files.read_bytes(path, "a pkdgrav3 parameter file", limit=MAX_SOURCE_CHARS)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = data[:err.start].count(b"\n") + 1
        raise UserError(f"{path}:{line}: not UTF-8 (byte 0x{data[err.start]:02x}); "
                        "expected a UTF-8 text parameter file") from None
    if dialect is not None and dialect not in DIALECTS:
        raise UserError(f"{path}: dialect {dialect!r} is unknown; expected one of {', '.join(DIALECTS)}")
    params = _build(text, str(path), path, dialect, overrides, require_infile, strict)
    return params


# -- derived settings -------------------------------------------------------------------

def box_lengths(params: Parameters) -> tuple:
    """(Lx, Ly, Lz) as pkdgrav3 derives them; 2023: ``dPeriod`` fills unset ``d{x,y,z}Period``.

    A length of 0 means "not periodic along that axis", as in pkdgrav3.
    """
    if params.dialect == "3.3":
        return tuple(float(v) for v in params["dPeriod"])
    lengths = []
    for axis in "xyz":
        name = f"d{axis}Period"
        if params.sources[name] == "default" and params.sources["dPeriod"] != "default":
            name = "dPeriod"
        lengths.append(float(params[name]))
    return tuple(lengths)


def hydro_solver(params: Parameters) -> str:
    """The hydro solver pkdgrav3 would run: SPH, MESHLESS (2023 bMeshlessHydro), MFM, MFV or NONE."""
    if params.dialect == "2023":
        if params.get("bNewSPH"):
            return "SPH"
        return "MESHLESS" if params.get("bMeshlessHydro") else "NONE"
    model = params["hydro_model"]
    if model.name == "NONE" and params.get("bMeshlessHydro"):
        return "MESHLESS"
    return model.name


def check_for_builtin_engine(params: Parameters) -> None:
    """Refuse what sphtest's built-in engine cannot do (gravity, a non-SPH solver).

    The file may still be right for pkdgrav3: ``sphtest check`` reports these as
    warnings, ``sphtest run`` on the built-in engine as errors.
    """
    if params["bDoGravity"]:
        place = params.where("bDoGravity")
        setting = "bDoGravity = 1" if params.sources["bDoGravity"] != "default" \
            else "bDoGravity = 1 (pkdgrav3's default)"
        raise UserError(f"{place}: {setting} asks for gravity, which sphtest's built-in engine does not have; "
                        "run it with --engine on pkdgrav3, or set bDoGravity = 0")
    solver = hydro_solver(params)
    if solver not in ("SPH", "NONE"):
        name = "hydro_model" if params.dialect == "3.3" and solver != "MESHLESS" else "bMeshlessHydro"
        raise UserError(f"{params.where(name)}: the {solver} hydro solver is pkdgrav3's; sphtest's built-in "
                        "engine is SPH only; expected SPH, or run it with --engine on pkdgrav3")


# -- writing ----------------------------------------------------------------------------

def _format(value, needs: set) -> str:
    if isinstance(value, Symbol):
        needs.add(value.enum)
        return repr(value)
    if isinstance(value, bool):
        return "True" if value else "False"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            needs.add("math")
            return "math.nan"
        if math.isinf(value):
            needs.add("math")
            return "math.inf" if value > 0 else "-math.inf"
        return repr(value)
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, list):
        return "[" + ", ".join(_format(v, needs) for v in value) + "]"
    raise TypeError(value)


def dumps(values: dict, dialect: str = DEFAULT_DIALECT, comment: str | None = None) -> str:
    """The text of a parameter file that pkdgrav3 itself can read (see :func:`write`)."""
    table = dialect_table(dialect)
    coerced = {}
    for name, value in values.items():
        if name not in table.specs:
            raise _unknown(name, dialect, "write")
        coerced[name] = _coerce_or_fail(table.specs[name], value, f"write: {name}")
    merged = defaults(dialect)
    merged.update(coerced)
    probe = Parameters(None, dialect, merged, {n: ("file" if n in coerced else "default") for n in merged})
    _check_contradictions(probe)
    needs: set = set()
    body = []
    for section in table.sections:
        names = [n for n, s in table.specs.items() if s.section == section and n in coerced]
        if not names:
            continue
        body.append(f"\n# {section}")
        width = max(len(n) for n in names)
        body.extend(f"{n:<{width}} = {_format(coerced[n], needs)}" for n in names)
    head = []
    extras = [n for n in coerced if n in SPHTEST_PARAMETERS]
    if extras:
        head.append(f"# sphtest-only: uses sphtest parameters ({', '.join(extras)}) that pkdgrav3 does not know")
    if comment:
        head.extend(f"# {line}".rstrip() for line in comment.splitlines())
    if "math" in needs:
        head.append("import math")
    enums = sorted(needs - {"math"})
    if enums:
        head.append(f"from PKDGRAV import {', '.join(enums)}")
    return "\n".join(head + body).lstrip("\n") + "\n"


def write(path, values: dict, dialect: str = DEFAULT_DIALECT, comment: str | None = None) -> None:
    """Write ``values`` as a parameter file pkdgrav3 can read, atomically.

    ``name = value`` lines grouped by pkdgrav3's sections; strings quoted, bools
    True/False, floats by ``repr`` (full precision), lists as Python lists, enums as
    ``HYDRO_MODEL.SPH`` with their import. Unknown names are refused. A file with
    sphtest's own parameters starts with a ``# sphtest-only`` line.
    """
    atomic.write_text(path, dumps(values, dialect, comment))
