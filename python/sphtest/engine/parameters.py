"""The one table of what a run reads: every engine setting and every parameter the runner uses.

Each row (:class:`Setting`) says which engine setting it fills (an attribute of
``_engine.Config`` and of :class:`~sphtest.engine.core.EngineConfig`, or None for what
the runner itself reads), its parameter-file name (pkdgrav3's, sphtest's own, or None
for engine options with no file name), its type, default, unit and help.

- pkdgrav3's parameters take pkdgrav3's own default and help (``PKDGRAV3``: from its
  ``parameters.toml`` in ``sphtest/data/pkdgrav3``), so the engine's defaults are the
  ones a parameter file at its defaults gives;
- sphtest's own parameters (``origin`` "sphtest") make a file sphtest-only; their
  default and help are here, and :mod:`sphtest.io.params` accepts them from here;
- engine options (``origin`` "engine") have no file name: threads, vector paths,
  the lazy drift, the symmetric force pass, the cell skin.

From it come :class:`EngineConfig` (its fields and defaults), ``EngineConfig.from_params``,
``sphtest check``'s listing, the README's table of sphtest's parameters
(:func:`markdown_table`) and the check of the compiled binding at import
(:func:`check_binding`): every engine row must be an attribute of ``_engine.Config``
and every attribute a row, so Python sets every value and the C++ defaults never
decide a result. Adding a switch is one row here and the code that reads it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

# iKernelType's kernels. The cubic spline is Monaghan's M4 (pkdgrav3's own help calls it M3).
KERNEL_NAMES = {0: "M4 cubic spline", 1: "Wendland C2", 2: "Wendland C4", 3: "Wendland C6"}
PKDGRAV3 = "pkdgrav3's default"   # a default or help taken from pkdgrav3's parameters.toml
DIALECT = "2023"                   # the dialect whose defaults the engine takes (the thesis's)


@dataclass(frozen=True)
class Setting:
    """One row of the table."""

    field: str | None               # the engine setting (EngineConfig / _engine.Config attribute); None: the runner's
    parameter: str | None           # the parameter-file name; None: no file name (an engine option, the box)
    kind: str                       # "bool" | "int" | "float" | "str" | "box"
    default: object                 # the value, or PKDGRAV3
    unit: str
    origin: str                     # "pkdgrav3" | "sphtest" | "engine"
    help: str                       # the text, or PKDGRAV3
    valid: Callable[[object], bool] | None = None
    expected: str = ""

    def default_value(self):
        """The default itself (pkdgrav3's from its table)."""
        if self.default is not PKDGRAV3:
            return self.default
        from ..io import params

        return params.defaults(DIALECT)[self.parameter]

    def convert(self, value):
        """``value`` as the engine takes it."""
        if self.kind == "box":
            return tuple(float(v) for v in value)
        return {"bool": bool, "int": int, "float": float, "str": str}[self.kind](value)


def _pkdgrav3(parameter, field=None, kind="float", unit="", domain=None):
    return Setting(field, parameter, kind, PKDGRAV3, unit, "pkdgrav3", PKDGRAV3, **(domain or {}))


# Domains: the values a run can use, checked by `check` and `run` alike (a NaN, an Inf, a zero
# Courant factor would hang a run or switch a criterion off without a word).
def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _positive(what):
    return {"valid": lambda v: _finite(v) and v > 0, "expected": f"{what} > 0 (finite)"}


def _non_negative(what):
    return {"valid": lambda v: _finite(v) and v >= 0, "expected": f"{what} >= 0 (finite)"}


def _factor(what):
    return {"valid": lambda v: _finite(v) and 0 < v <= 1, "expected": f"{what} in (0, 1]"}


def _count(low, high, what):
    return {"valid": lambda v: low <= v <= high, "expected": f"{what} from {low} to {high}"}


def _name(what, empty_ok=False):
    return {"valid": lambda v: "\0" not in v and (empty_ok or v != ""),
            "expected": f"{what}{'' if empty_ok else ' (not empty)'} without NUL bytes"}


_STEPS = 1 << 62   # more base steps than any run will take


def _sphtest(parameter, field, kind, default, help, unit="", valid=None, expected=""):
    return Setting(field, parameter, kind, default, unit, "sphtest", help, valid, expected)


def _engine(field, kind, default, help, unit=""):
    return Setting(field, None, kind, default, unit, "engine", help)


# (name, type, unit, domain) of the pkdgrav3 parameters the runner and the checks read beside the engine's.
_BOX_LENGTH = _non_negative("a box length (0: not periodic along that axis)")
_INTERVAL = _count(0, _STEPS, "an interval in base steps (0: never)")
_READ_BY_THE_RUNNER = (
    ("achInFile", "str", "", _name("a file name", empty_ok=True)), ("achOutName", "str", "", _name("a name")),
    ("nSteps", "int", "", _count(0, _STEPS, "a number of base steps")),
    ("dDelta", "float", "code time", _non_negative("a base step")),
    ("iOutInterval", "int", "base steps", _INTERVAL), ("iLogInterval", "int", "base steps", _INTERVAL),
    ("iCheckInterval", "int", "base steps", _INTERVAL), ("bStandard", "bool", "", None), ("bPeriodic", "bool", "", None),
    ("dPeriod", "float", "code length", _BOX_LENGTH), ("dxPeriod", "float", "code length", _BOX_LENGTH),
    ("dyPeriod", "float", "code length", _BOX_LENGTH), ("dzPeriod", "float", "code length", _BOX_LENGTH),
    ("dKpcUnit", "float", "kpc", _positive("a length unit")), ("dMsolUnit", "float", "Msol", _positive("a mass unit")),
    ("dGasConst", "float", "", _positive("a gas constant")),
    ("dMeanMolWeight", "float", "", _positive("a mean molecular weight")),
    # the solver, gravity, the prediction switches
    ("bDoGravity", "bool", "", None), ("bDoGas", "bool", "", None), ("bNewSPH", "bool", "", None),
    ("hydro_model", "int", "", None), ("bGasBuiltinIdeal", "bool", "", None),
    ("bGasOnTheFlyPrediction", "bool", "", None), ("bGasConsistentPrediction", "bool", "", None),
)

TABLE: tuple = (
    # -- the engine's settings, in _engine.Config's order
    _sphtest("iSphDimension", "dim", "int", 3, "number of space dimensions of the run: 1, 2 or 3 (kernel "
             "normalisation follows)", valid=lambda v: v in (1, 2, 3), expected="1, 2 or 3"),
    Setting("box", None, "box", (1.0, 1.0, 1.0), "code length", "pkdgrav3",
            "periodic box lengths, as pkdgrav3 derives them from dxPeriod, dyPeriod, dzPeriod and dPeriod"),
    _pkdgrav3("iKernelType", "kernel", "int", domain={
        "valid": lambda v: v in KERNEL_NAMES,
        "expected": "0 (M4 cubic spline), 1, 2 or 3 (Wendland C2, C4, C6)"}),
    _pkdgrav3("nSmooth", "n_smooth", domain=_count(1, 100000, "a neighbour number")),
    _pkdgrav3("dConstAlpha", "alpha", domain=_non_negative("a viscosity coefficient")),
    _pkdgrav3("dConstBeta", "beta", domain=_non_negative("a viscosity coefficient")),
    _pkdgrav3("dConstGamma", "gamma", domain={"valid": lambda v: _finite(v) and v > 1,
                                              "expected": "an adiabatic index > 1 (finite)"}),
    _pkdgrav3("dEtaCourant", "eta_courant", domain=_factor("a Courant factor")),
    _pkdgrav3("dEta", "eta_accel", domain=_factor("an acceleration-criterion factor")),
    _sphtest("bSphCourantStep", "courant_step", "bool", True,
             "Courant criterion dt = dEtaCourant (fBall/2) / v_signal on"),
    _sphtest("bSphAccelStep", "accel_step", "bool", True,
             "acceleration criterion dt = dEta sqrt((fBall/2) / |a|) on; pkdgrav3 before its 2023-05-24 fix "
             "(commit 62c6c66a) effectively had it off for gas without gravity"),
    _sphtest("bSphRungLimiter", "rung_limiter", "bool", True,
             "neighbour rung limiter: a particle's rung stays within 2 of its neighbours', inactive neighbours "
             "woken (Saitoh & Makino 2009)"),
    _sphtest("bSphPkdgravSteps", "pkdgrav_steps", "bool", False,
             "time steps exactly as pkdgrav3: a rung's step up to twice its criterion, and a Courant signal "
             "velocity from the particle's own sound speed only (sphtest's default takes the pair's larger one "
             "and keeps steps within the criterion)"),
    _pkdgrav3("iMaxRung", "max_rung", "int", domain=_count(0, 63, "a rung")),
    _pkdgrav3("dVelocityDamper", "velocity_damper", unit="e-foldings of v per base step",
              domain=_non_negative("a damping rate")),
    _pkdgrav3("bGasIsentropic", "isentropic", "bool"),
    _sphtest("bSphBalsara", "balsara", "bool", False, "Balsara switch on the artificial viscosity"),
    _sphtest("dSphConductivity", "conductivity", "float", 0.0, "artificial conductivity coefficient (Price 2008; "
             "0: off)", **_non_negative("a coefficient")),
    _pkdgrav3("dBallSizeLimit", "ball_size_limit", unit="code length",
              domain={"valid": lambda v: v > 0, "expected": "a length > 0 (math.inf: no limit)"}),
    _sphtest("dSphDensityTol", "density_tol", "float", 1e-4, "relative tolerance of the density / smoothing-length "
             "solve (the kernel-number condition)", valid=lambda v: 0 < v < 1, expected="a tolerance in (0, 1)"),
    _sphtest("iSphMaxSubsteps", "max_substeps", "int", 16384, "most substeps a base step may take; a step that "
             "needs more (a dDelta far above the particles' time steps) stops the run with a fault naming the "
             "particle", "substeps", valid=lambda v: 1 <= v <= 1 << 40, expected="a count from 1 to 2^40"),
    _sphtest("bSphKeepStepStart", "keep_step_start", "bool", False, "keep a copy of each base step's start "
             "(150 bytes a particle): a signal stops a run between substeps, a fault leaves the state as the step "
             "found it (0: a signal stops the run at the step's end)"),
    _engine("threads", "int", 0, "OpenMP threads (0: by the particle count, at most OMP_NUM_THREADS or the cores); `--threads`"),
    _engine("pin_threads", "bool", True, "taking every core this process may use: each thread held on a core of "
            "its own for a step (False: the kernel places them; OMP_PROC_BIND, OMP_PLACES or GOMP_CPU_AFFINITY "
            "set: the user's binding)"),
    _engine("simd", "bool", True, "vector kernels where the CPU has them (False: the scalar loops)"),
    _engine("lazy_drift", "bool", True, "drift only the cells a substep reads (False: every particle)"),
    _engine("symmetric_forces", "bool", True, "all active: each pair once, for both (False: each particle its own)"),
    _engine("cell_skin", "float", 0.25, "drift before a substep rebuilds its cells (0: always)", "cell widths"),
    # -- what the runner reads besides (sphtest run, relax PARFILE), and what the checks read
    *(_pkdgrav3(name, kind=kind, unit=unit, domain=domain) for name, kind, unit, domain in _READ_BY_THE_RUNNER),
)
ENGINE = tuple(s for s in TABLE if s.field is not None)


def sphtest_parameters() -> tuple:
    """sphtest's own parameters (a file that sets one is sphtest-only)."""
    return tuple(s for s in TABLE if s.origin == "sphtest")


def domains() -> tuple:
    """The rows with a parameter-file name and a domain (``valid``, ``expected``)."""
    return tuple(s for s in TABLE if s.parameter is not None and s.valid is not None)


def listed_parameters() -> tuple:
    """Every parameter-file name a sphtest run reads (``sphtest check`` shows them even at their defaults)."""
    return tuple(s.parameter for s in TABLE if s.parameter is not None)


def engine_default(setting: Setting):
    """The engine's default for a setting: the row's (pkdgrav3's for pkdgrav3 parameters), converted."""
    return setting.convert(setting.default_value())


def engine_values(values: dict) -> dict:
    """{engine setting: value} from effective parameter values (a dict; a missing name takes the row's default).

    The box and the threads are not in a parameter file's values by these names: the
    caller sets them.
    """
    return {s.field: s.convert(values[s.parameter] if s.parameter in values else s.default_value())
            for s in ENGINE if s.parameter is not None}


def binding_fields(config_class) -> set:
    """The settings a compiled ``Config`` class has (its read-write properties)."""
    return {name for name in dir(config_class) if not name.startswith("_")
            and isinstance(getattr(config_class, name, None), property)}


def check_binding(config_class) -> None:
    """Refuse a compiled engine whose ``Config`` does not match the table, naming the setting."""
    have = binding_fields(config_class)
    for s in ENGINE:
        if s.field not in have:
            raise RuntimeError(f"sphtest._engine.Config has no setting {s.field!r} (parameter "
                               f"{s.parameter or 'none'}) of sphtest.engine.parameters; expected an engine built "
                               "from this source (rebuild the extension)")
    rows = {s.field for s in ENGINE}
    for name in sorted(have - rows):
        raise RuntimeError(f"sphtest._engine.Config.{name} has no row in sphtest.engine.parameters; expected one, "
                           "so that Python sets it and the C++ default never decides a result")


def _shown(value) -> str:
    if isinstance(value, bool):
        return "1" if value else "0"
    return f"{value:g}" if isinstance(value, float) else str(value)


def markdown_table() -> str:
    """The README's table of sphtest's own parameters (the README holds exactly this text)."""
    lines = ["| name | type | default | unit | meaning |", "|---|---|---|---|---|"]
    for s in sphtest_parameters():
        meaning = s.help.replace("|", "\\|")   # a bar would end the cell
        lines.append(f"| `{s.parameter}` | {s.kind} | {_shown(s.default)} | {s.unit or '-'} | {meaning} |")
    return "\n".join(lines) + "\n"
