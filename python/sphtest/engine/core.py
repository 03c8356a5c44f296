"""The Python face of the compiled engine: settings from pkdgrav3 parameters,
particles in input order, faults as one-line errors.

The C++ object keeps particles sorted by cell for memory locality; its array
attributes (``sim.raw.pos`` etc.) are zero-copy numpy views in that internal
order, with ``sim.raw.iorder`` giving each particle's index in the input.
``Engine.state()`` returns copies in input order, which is what files want.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field, make_dataclass

import numpy as np

from ..errors import EngineFault, UserError
from .threads import engine_threads, wait_policy

with wait_policy():  # libgomp reads it once, as the extension loads
    from .. import _engine
from . import parameters


def _from_params(cls, values: dict, threads: int = 0) -> "EngineConfig":
    """Settings from effective pkdgrav3 parameter values (a dict; a missing name takes its default)."""
    if "dPeriod" in values and isinstance(values["dPeriod"], (list, tuple)):
        box = tuple(float(x) for x in values["dPeriod"])
    else:
        period = float(values.get("dPeriod", _BOX.default_value()[0]))
        box = tuple(float(values.get(n, period)) for n in ("dxPeriod", "dyPeriod", "dzPeriod"))
    return cls(**parameters.engine_values(values), box=box, threads=threads)


def _to_native(self) -> "_engine.Config":
    """The compiled engine's settings, every one of them set from here."""
    c = _engine.Config()
    for key, value in asdict(self).items():
        setattr(c, key, list(value) if key == "box" else value)
    return c


_TYPES = {"bool": bool, "int": int, "float": float, "str": str, "box": tuple}
_BOX = next(s for s in parameters.ENGINE if s.field == "box")
parameters.check_binding(_engine.Config)
# The engine's settings: one field per engine row of the parameter table, with its default.
EngineConfig = make_dataclass(
    "EngineConfig",
    [(s.field, _TYPES[s.kind], field(default=parameters.engine_default(s))) for s in parameters.ENGINE],
    namespace={"from_params": classmethod(_from_params), "to_native": _to_native,
               "__doc__": "Engine settings: the engine rows of sphtest.engine.parameters (field = setting)."},
)
EngineConfig.__module__ = __name__


class StepInterrupted(Exception):
    """A base step stopped between substeps on request; the engine is back at the step's start
    (``keep_step_start``: without it a stop request waits for the step's end)."""


@dataclass
class StepRecord:
    """What one base step did (the machine-readable per-step log)."""

    step: int
    time: float
    dt_min: float
    dt_max: float
    substeps: int
    rung_histogram: list
    density_interactions: int
    force_interactions: int
    particle_updates: int
    kinetic: float = 0.0
    thermal: float = 0.0
    total: float = 0.0
    momentum: list = field(default_factory=list)
    angular_momentum: list = field(default_factory=list)  # sum m (r x v)
    force: list = field(default_factory=list)             # sum m a
    virial: float = 0.0                                   # sum m (r . a)
    wall_seconds: float = 0.0
    # Seconds of the step by engine phase: cells (builds and the re-sort), marking
    # (whose density a partial substep needs), density, forces, integrate (the rest).
    phase_seconds: dict = field(default_factory=dict)
    threads: int = 1  # OpenMP threads the step ran with
    pinned: bool = False  # each on a core of its own (EngineConfig.pin_threads)


class Engine:
    """An SPH particle set advancing on the compiled engine.

    ``pos``, ``vel`` are (N, d) or (N, 3) arrays, ``mass`` and ``u`` (specific
    internal energy in code units) length-N arrays, all in input order.
    """

    def __init__(self, pos, vel, mass, u, config: EngineConfig, time: float = 0.0):
        pos = np.asarray(pos, dtype=np.float64)
        n = pos.shape[0]
        pos3 = np.zeros((n, 3))
        pos3[:, : pos.shape[1] if pos.ndim == 2 else 1] = pos if pos.ndim == 2 else pos[:, None]
        vel = np.zeros((n, 3)) if vel is None else np.asarray(vel, dtype=np.float64)
        vel3 = np.zeros((n, 3))
        vel3[:, : vel.shape[1] if vel.ndim == 2 else 1] = vel if vel.ndim == 2 else vel[:, None]
        mass = np.broadcast_to(np.asarray(mass, dtype=np.float64), (n,)).copy()
        u = np.broadcast_to(np.asarray(u, dtype=np.float64), (n,)).copy()
        self.config = config
        native = config.to_native()
        native.threads = engine_threads(config.threads, n)
        try:
            self.raw = _engine.Simulation(pos3, vel3, mass, u, native, float(time))
        except ValueError as err:
            raise UserError(f"engine: {err}") from None
        self._order_cache = None

    # -- running -----------------------------------------------------------
    def compute_density(self) -> None:
        """Density, smoothing length, pressure and sound speed at the current state."""
        try:
            self.raw.compute_density()
        except _engine.SimulationFault as err:
            raise EngineFault(str(err)) from None

    def compute_forces(self) -> None:
        """Density and forces (acc, dent, time-step criteria) of every particle at the current state."""
        try:
            self.raw.compute_forces()
        except _engine.SimulationFault as err:
            raise EngineFault(str(err)) from None

    def step(self, dDelta: float, stop=None) -> StepRecord:
        """Advance one base step. On a guard fault the state is the step's start when
        ``keep_step_start`` kept it; else it is where the fault found it, and the engine
        refuses to go on from there.

        Between substeps Python's signal handlers run; a KeyboardInterrupt ends the step
        (at its start, or mid-step as above). With the start kept, ``stop()`` (if given) is
        asked as well, and true ends the step at its start as :class:`StepInterrupted`;
        without it the step runs to its end, where the caller asks again.
        """
        import time as _time

        start = _time.perf_counter()
        try:
            st = self.raw.step(float(dDelta), stop)
        except _engine.SimulationFault as err:
            raise EngineFault(str(err)) from None
        except _engine.StepInterrupted as err:
            raise StepInterrupted(str(err)) from None
        rec = StepRecord(step=self.raw.steps_done, wall_seconds=_time.perf_counter() - start, **st)
        rec.total = rec.kinetic + rec.thermal
        return rec

    # -- input-order access ---------------------------------------------------
    def _inverse(self) -> np.ndarray:
        """Internal slot of each input particle."""
        inv = np.empty(self.raw.n, dtype=np.int64)
        inv[self.raw.iorder] = np.arange(self.raw.n)
        return inv

    def get(self, name: str) -> np.ndarray:
        """A copy of one particle array (pos, vel, rho, fball, u, ...) in input order."""
        return np.array(getattr(self.raw, name)[self._inverse()])

    STATE_ARRAYS = ("pos", "vel", "acc", "mass", "u", "rho", "fball", "omega", "pressure", "sound",
                    "divv", "curlv", "rung")

    def state(self, names=STATE_ARRAYS) -> dict:
        """Copies of these particle arrays (default: every one) in input order, plus ``time``."""
        inv = self._inverse()
        out = {name: np.array(getattr(self.raw, name)[inv]) for name in names}
        out["time"] = self.raw.time
        return out

    def set_u(self, u) -> None:
        """New specific internal energies (input order) at the current density."""
        u = np.broadcast_to(np.asarray(u, dtype=np.float64), (self.raw.n,))
        self.raw.set_u(np.ascontiguousarray(u[self.raw.iorder]))

    def set_vel(self, vel) -> None:
        vel = np.asarray(vel, dtype=np.float64)
        v3 = np.zeros((self.raw.n, 3))
        v3[:, : vel.shape[1]] = vel
        self.raw.set_vel(np.ascontiguousarray(v3[self.raw.iorder]))

    # -- totals ---------------------------------------------------------------
    @property
    def time(self) -> float:
        return self.raw.time

    @property
    def n(self) -> int:
        return self.raw.n

    # Totals are summed by the engine in fixed chunks: the same bits on any thread count.
    def kinetic_energy(self) -> float:
        return self.raw.totals()["kinetic"]

    def thermal_energy(self) -> float:
        return self.raw.totals()["thermal"]

    def momentum(self) -> np.ndarray:
        return np.array(self.raw.totals()["momentum"])
