"""Types of sphtest's compiled SPH engine (``cpp/bindings.cpp``); use it through :mod:`sphtest.engine`.

Particle arrays are zero-copy views of the engine's own buffers in its internal,
cell-sorted order (``iorder`` maps back to the input order); a view lives as long
as its Simulation.
"""
from typing import Callable, Sequence, TypedDict

import numpy as np
import numpy.typing as npt

Float64Array = npt.NDArray[np.float64]

openmp: bool  # built with OpenMP


class SimulationFault(RuntimeError):
    """A guard fired in a step (a particle that cannot be resolved, a runaway); the state is the last good one."""


class StepInterrupted(RuntimeError):
    """A step's ``stop()`` said stop between substeps; the state is the step's start."""


def kernel_w(type: int, dim: int, r: npt.ArrayLike, H: float) -> Float64Array:
    """W(r, H) with support radius H = fBall, for kernel ``type`` (iKernelType) in ``dim`` dimensions."""
def kernel_dwdr(type: int, dim: int, r: npt.ArrayLike, H: float) -> Float64Array:
    """dW/dr(r, H)."""
def kernel_norm(type: int, dim: int) -> float:
    """The kernel's normalisation constant in ``dim`` dimensions."""


class Config:
    """Engine settings; every one is set from sphtest.engine.parameters (EngineConfig.to_native)."""

    dim: int
    box: list[float]          # 3 lengths
    kernel: int
    n_smooth: float
    alpha: float
    beta: float
    gamma: float
    eta_courant: float
    eta_accel: float
    courant_step: bool
    accel_step: bool
    rung_limiter: bool
    pkdgrav_steps: bool
    max_rung: int
    velocity_damper: float
    isentropic: bool
    balsara: bool
    conductivity: float
    ball_size_limit: float
    density_tol: float
    max_substeps: int
    keep_step_start: bool
    threads: int
    pin_threads: bool
    simd: bool
    lazy_drift: bool
    symmetric_forces: bool
    cell_skin: float

    def __init__(self) -> None: ...


class Totals(TypedDict):
    kinetic: float
    thermal: float
    momentum: list[float]
    angular_momentum: list[float]   # sum m (r x v)
    force: list[float]              # sum m a
    virial: float                   # sum m (r . a)


class StepStats(TypedDict):
    time: float
    dt_min: float
    dt_max: float
    substeps: int
    rung_histogram: list[int]
    density_interactions: int
    force_interactions: int
    particle_updates: int
    threads: int
    pinned: bool                      # each thread on a core of its own for the step
    phase_seconds: dict[str, float]   # cells, marking, density, forces, integrate
    kinetic: float
    thermal: float
    momentum: list[float]
    angular_momentum: list[float]
    force: list[float]
    virial: float


class Simulation:
    """A gas particle set in a periodic box, advanced by kick-drift-kick over rungs."""

    def __init__(self, pos: npt.ArrayLike, vel: npt.ArrayLike, mass: npt.ArrayLike, u: npt.ArrayLike,
                 config: Config, time: float = 0.0) -> None:
        """``pos``, ``vel``: (N, 3); ``mass``, ``u`` (specific internal energy): (N,); input order."""
    def compute_density(self) -> None: ...
    def compute_forces(self) -> None: ...
    def step(self, dDelta: float, stop: Callable[[], bool] | None = None) -> StepStats:
        """One base step of ``dDelta``; raises SimulationFault (state restored) when a guard fires.

        Between substeps Python's signal handlers run, then ``stop()``: an exception they
        raise, or ``stop()`` true (StepInterrupted), ends the step restored to its start."""
    def marked_for(self, active: Sequence[int]) -> list[int]:
        """Per particle (internal order), 1 where the density of a substep with these ``active`` ones is needed."""
    def set_u(self, u: npt.ArrayLike) -> None:
        """New specific internal energies (internal order) at the current density."""
    def set_vel(self, vel: npt.ArrayLike) -> None:
        """New velocities (N, 3), internal order."""
    def totals(self) -> Totals:
        """Kinetic and thermal energy, momentum, angular momentum, force and virial, summed in fixed chunks (the same bits on any thread count)."""
    def restore(self, time: float, steps: int) -> None:
        """After a checkpoint's arrays were copied back into the views: the time and the steps done."""
    def force_plan_unordered_conflicts(self) -> int:
        """Pairs of force blocks that may add to one particle without an order in the last plan (-1: none yet)."""

    @property
    def time(self) -> float: ...
    @property
    def steps_done(self) -> int: ...
    @property
    def n(self) -> int: ...
    @property
    def drift_walks(self) -> int:
        """Lazy drifts replayed for a support grown past its batch."""

    density_interactions: int
    force_interactions: int
    symmetric_force_passes: int
    symmetric_three_colour_passes: int
    symmetric_tail_particles: int
    particle_updates: int

    # Particle arrays (internal order), views into the engine's buffers.
    pos: Float64Array         # (N, 3)
    vel: Float64Array         # (N, 3)
    acc: Float64Array         # (N, 3)
    mass: Float64Array
    u: Float64Array           # specific internal energy
    rho: Float64Array
    fball: Float64Array       # support radius 2h
    omega: Float64Array       # grad-h factor
    divv: Float64Array
    curlv: Float64Array
    dent: Float64Array        # d(ent)/dt
    ent: Float64Array         # the thermal variable: A = P / rho^gamma when isentropic, else u
    dt_courant: Float64Array
    dt_accel: Float64Array
    rung: npt.NDArray[np.int32]
    iorder: npt.NDArray[np.int64]   # each particle's index in the input
    # Functions of the arrays above (from u, rho, div v, |curl v|, fball), each read a fresh copy.
    pressure: Float64Array
    sound: Float64Array
    balsara: Float64Array
