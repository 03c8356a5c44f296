"""The compiled engine: kernels, neighbour search, density, conservation, damping, guards."""
import math
import os
import signal
import threading

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from sphtest import _engine
from sphtest.engine import Engine, EngineConfig, StepInterrupted
from sphtest.engine.runner import CHECKPOINT_ARRAYS
from sphtest.errors import EngineFault, UserError

from random_gas import uniform_positions

SURFACE = {1: 2.0, 2: 2.0 * math.pi, 3: 4.0 * math.pi}


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("kernel", [0, 1, 2, 3])
def test_kernel_integrates_to_one(kernel, dim):
    H = 0.7
    r = np.linspace(0.0, H, 400001)
    w = _engine.kernel_w(kernel, dim, r, H)
    integral = np.trapezoid(w * SURFACE[dim] * r ** (dim - 1), r)
    assert abs(integral - 1.0) < 1e-6


@pytest.mark.parametrize("kernel,K", [(0, 8.0), (1, 21 / 2), (2, 495 / 32), (3, 1365 / 64)])
def test_3d_normalisation_is_pkdgrav3s(kernel, K):
    # pkdgrav3 SPHOptions.h: W = K / (pi fBall^3) w(r / fBall)
    assert _engine.kernel_norm(kernel, 3) * math.pi == pytest.approx(K, rel=1e-13)


def test_cubic_spline_1d_2d_normalisation_closed_form():
    # With H = 2h these are the textbook 2/(3h) and 10/(7 pi h^2).
    assert _engine.kernel_norm(0, 1) == pytest.approx(4.0 / 3.0, rel=1e-13)
    assert _engine.kernel_norm(0, 2) == pytest.approx(40.0 / (7.0 * math.pi), rel=1e-13)


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("kernel", [0, 1, 2, 3])
def test_kernel_gradient_is_derivative(kernel, dim):
    H = 1.3
    r = np.linspace(0.01, 1.29, 500)
    eps = 1e-6
    fd = (_engine.kernel_w(kernel, dim, r + eps, H) - _engine.kernel_w(kernel, dim, r - eps, H)) / (2 * eps)
    dw = _engine.kernel_dwdr(kernel, dim, r, H)
    assert np.max(np.abs(fd - dw)) < 1e-6 * np.max(np.abs(dw))


def brute_density(pos, mass, fball, box, dim, kernel):
    """rho_i = sum_j m_j W(|r_ij|, H_i) over all j, minimum image, in numpy."""
    d = pos[:, None, :dim] - pos[None, :, :dim]
    L = np.asarray(box[:dim])
    d -= L * np.rint(d / L)
    r = np.sqrt((d ** 2).sum(-1))
    rho = np.empty(len(pos))
    for i in range(len(pos)):  # test-side reference, small N
        rho[i] = np.sum(mass * _engine.kernel_w(kernel, dim, r[i], fball[i]))
    return rho


def ball_volume(dim, H):
    return {1: 2 * H, 2: math.pi * H ** 2, 3: 4 / 3 * math.pi * H ** 3}[dim]


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    dim=st.sampled_from([1, 2, 3]),
    thin=st.sampled_from([1.0, 0.5, 0.25, 0.125]),
    kernel=st.sampled_from([0, 1, 3]),
    on_boundary=st.booleans(),
)
def test_density_equals_brute_force_sum(seed, dim, thin, kernel, on_boundary):
    """Any missed periodic image or pair counted twice changes rho; thin boxes hold 1-2 cells."""
    rng = np.random.default_rng(seed)
    box = (1.0, thin, thin)[:3]
    n = {1: 60, 2: 300, 3: 900}[dim]
    n_smooth = {1: 6.0, 2: 20.0, 3: 40.0}[dim]
    pos = uniform_positions(rng, dim, n, box)
    if on_boundary:  # exactly on the lower faces, where cells wrap (1D: one particle only)
        pos[: (n // 10 if dim > 1 else 1), 0] = -0.5 * box[0]
        if dim > 1:
            pos[n // 10: n // 5, 1] = -0.5 * box[1]
    mass = rng.uniform(0.5, 1.5, n) / n
    eng = Engine(pos, None, mass, 1.0, EngineConfig(dim=dim, box=box, kernel=kernel, n_smooth=n_smooth))
    try:
        eng.compute_density()
    except EngineFault as err:
        assert "half the box" in str(err)  # too few particles across a thin box: refused, not wrong
        return
    rho, fball = eng.get("rho"), eng.get("fball")
    assert np.allclose(rho, brute_density(eng.get("pos"), mass, fball, box, dim, kernel), rtol=1e-12, atol=0)
    # The kernel-number condition holds to the solver tolerance.
    counts = np.array([
        ball_volume(dim, fball[i]) * np.sum(_engine.kernel_w(kernel, dim, r, fball[i]))
        for i, r in enumerate(_distances(eng.get("pos"), box, dim))
    ])
    assert np.max(np.abs(counts - n_smooth)) <= 1e-4 * n_smooth * 1.0001


@pytest.mark.parametrize("dim,thin,n,n_smooth", [(1, 1.0, 400, 6.0), (2, 0.25, 1500, 20.0), (3, 1.0, 4000, 40.0),
                                                (3, 0.125, 4000, 40.0), (3, 1.0, 20000, 20.0)])
def test_vector_neighbour_selection_is_the_scalar_one_bit_for_bit(dim, thin, n, n_smooth):
    """The vector selection (AVX-512 or AVX2, whichever the build has, searching the
    candidates each part of a cell shares where the cell has enough particles) finds
    the scalar loop's neighbours in its order with its distances: the density pass then
    sums the same terms in the same order, so rho, fBall and div v agree bit for bit.
    At 20000 and nSmooth 20 the grid is 8 cells across, so the parts of the inner cells
    have no periodic image among their candidates (and carry no shifts)."""
    rng = np.random.default_rng(7)
    box = (1.0, thin, thin)
    pos = uniform_positions(rng, dim, n, box)
    pos[: (n // 20 if dim > 1 else 1), 0] = -0.5 * box[0]  # on the wrapping face (1D: coincident beyond one)
    vel = rng.normal(0, 1, (n, 3))
    mass = rng.uniform(0.5, 1.5, n) / n
    got = []
    for simd in (True, False):
        cfg = EngineConfig(dim=dim, box=box, n_smooth=n_smooth, simd=simd)
        eng = Engine(pos, vel, mass, 1.0, cfg)
        eng.compute_density()
        got.append({k: eng.get(k) for k in ("rho", "fball", "divv", "curlv")})
    for k in got[0]:
        assert np.array_equal(got[0][k], got[1][k]), k


def _distances(pos, box, dim):
    d = pos[:, None, :dim] - pos[None, :, :dim]
    L = np.asarray(box[:dim])
    d -= L * np.rint(d / L)
    return np.sqrt((d ** 2).sum(-1))


def lattice(n, dim, box=(1.0, 1.0, 1.0)):
    axes = [(np.arange(n[k]) + 0.5) / n[k] * box[k] - 0.5 * box[k] for k in range(dim)]
    grids = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.ravel() for g in grids], axis=1)


@pytest.mark.parametrize("dim,n", [(1, (64,)), (2, (24, 24)), (3, (12, 12, 12))])
def test_lattice_density_is_uniform_and_exact(dim, n):
    pos = lattice(n, dim)
    N = len(pos)
    eng = Engine(pos, None, 1.0 / N, 1.0, EngineConfig(dim=dim, n_smooth={1: 5, 2: 20, 3: 40}[dim]))
    eng.compute_density()
    rho = eng.get("rho")
    assert np.ptp(rho) < 1e-12
    ref = brute_density(eng.get("pos"), np.full(N, 1.0 / N), eng.get("fball"), (1, 1, 1), dim, 0)
    assert np.allclose(rho, ref, rtol=1e-12)
    assert abs(rho.mean() - 1.0) < 0.01  # the SPH estimate of a unit-density lattice


def test_density_matches_pkdgrav3_output(thesis_dir):
    """The real pkdgrav3 relaxation output: same particles, cubic spline, nSmooth 32."""
    from sphtest.io import tipsy

    snap = tipsy.read(thesis_dir / "sod_ic_grid_isentrope_right_relaxed1600.tipsy")
    g = snap.gas
    eng = Engine(snap.gas_pos(), None, g["mass"], 1.0,
                 EngineConfig(dim=3, box=(1.0, 0.125, 0.125), kernel=0, n_smooth=32, gamma=1.4))
    eng.compute_density()
    rho, fball = eng.get("rho"), eng.get("fball")
    assert np.max(np.abs(rho / g["rho"] - 1)) < 2e-5   # float32 file values
    assert np.max(np.abs(fball / 2 / g["hsmooth"] - 1)) < 2e-4
    ns = 4 / 3 * np.pi * fball ** 3 * rho / g["mass"]
    assert abs(ns.mean() - 32) < 1e-3 and ns.std() < 3e-3


def shear_and_pressure_flow(n=10, seed=1):
    """3D box with a pressure bump and random velocities: every force term works."""
    rng = np.random.default_rng(seed)
    pos = lattice((n, n, n), 3) + rng.uniform(-0.2, 0.2, (n ** 3, 3)) / n
    vel = 0.1 * rng.standard_normal((n ** 3, 3))
    u = 1.0 + 0.5 * np.exp(-np.sum(pos ** 2, axis=1) / 0.02)
    return pos, vel, np.full(n ** 3, 1.0 / n ** 3), u


def test_momentum_conserved_to_round_off():
    pos, vel, mass, u = shear_and_pressure_flow()
    eng = Engine(pos, vel, mass, u, EngineConfig(n_smooth=40, max_rung=1, alpha=1.0, beta=2.0))
    p0 = eng.momentum()
    scale = np.sum(mass * np.linalg.norm(vel, axis=1))
    for _ in range(30):
        rec = eng.step(0.002)
        assert rec.rung_histogram == [len(mass)]  # one rung: every pair kicked together
    assert np.max(np.abs(eng.momentum() - p0)) < 1e-13 * scale


def test_momentum_with_rungs_stays_small():
    pos, vel, mass, u = shear_and_pressure_flow()
    eng = Engine(pos, vel, mass, u, EngineConfig(n_smooth=40, eta_courant=0.2))
    p0 = eng.momentum()
    scale = np.sum(mass * np.linalg.norm(vel, axis=1))
    rungs = set()
    for _ in range(10):
        rec = eng.step(0.02)
        rungs.add(len(rec.rung_histogram))
    assert max(rungs) > 1  # the test really exercises several rungs
    assert np.max(np.abs(eng.momentum() - p0)) < 1e-3 * scale


@pytest.mark.parametrize("isentropic", [True, False])
def test_energy_conserved_in_smooth_flow(isentropic):
    """A sound wave in 3D: kinetic + thermal constant to 1e-4 over 100 steps."""
    pos = lattice((32, 8, 8), 3, box=(1.0, 0.25, 0.25))
    N = len(pos)
    k = 2 * np.pi
    vel = np.zeros((N, 3))
    vel[:, 0] = 1e-3 * np.sin(k * pos[:, 0])
    eng = Engine(pos, vel, 0.0625 / N, 1.0,
                 EngineConfig(box=(1.0, 0.25, 0.25), n_smooth=32, isentropic=isentropic, alpha=1.0))
    eng.compute_density()
    e0 = eng.kinetic_energy() + eng.thermal_energy()
    for _ in range(100):
        rec = eng.step(0.005)
    assert abs(rec.total - e0) / e0 < 1e-4
    assert eng.kinetic_energy() > 0


def test_damping_is_exactly_exp_minus_damper_per_base_step():
    """A lattice moving as a whole feels no force: only the damper changes v."""
    pos = lattice((8, 8, 8), 3)
    N = len(pos)
    vel = np.tile([0.01, -0.02, 0.005], (N, 1))
    eng = Engine(pos, vel, 1.0 / N, 1.0, EngineConfig(n_smooth=32, velocity_damper=0.3))
    for step in range(1, 4):
        eng.step(0.01)
        assert np.allclose(eng.get("vel"), vel * math.exp(-0.3 * step), rtol=1e-10, atol=1e-15)


def test_same_result_on_one_two_and_three_threads():
    # 14^3 = 2744 particles: above the engine's parallel threshold (2048), so the threads
    # run; three split every range unevenly (the scatter lists' slots among them).
    pos, vel, mass, u = shear_and_pressure_flow(n=14)
    results, records = [], []
    for threads in (1, 2, 3):
        eng = Engine(pos, vel, mass, u, EngineConfig(n_smooth=32, threads=threads))
        records.append([eng.step(0.01) for _ in range(4)])
        results.append(eng.state())
    for other in results[1:]:
        for name in ("pos", "vel", "rho", "u", "fball"):
            assert np.array_equal(results[0][name], other[name]), name
    # Totals are summed in fixed chunks: the same bits on any thread count.
    for other in records[1:]:
        for a, b in zip(records[0], other):
            assert (a.kinetic, a.thermal, a.momentum) == (b.kinetic, b.thermal, b.momentum)
            assert a.rung_histogram == b.rung_histogram and a.particle_updates == b.particle_updates


def test_step_record_totals_and_phase_seconds():
    pos, vel, mass, u = shear_and_pressure_flow(n=8)
    eng = Engine(pos, vel, mass, u, EngineConfig(n_smooth=32))
    rec = eng.step(0.01)
    v, m = eng.get("vel"), np.broadcast_to(mass, (len(pos),))
    assert rec.kinetic == pytest.approx(0.5 * np.sum(m * (v ** 2).sum(1)), rel=1e-12)
    assert rec.thermal == pytest.approx(np.sum(m * eng.get("u")), rel=1e-12)
    assert np.allclose(rec.momentum, (m[:, None] * v).sum(0), rtol=0, atol=1e-14)
    assert set(rec.phase_seconds) == {"cells", "marking", "density", "forces", "integrate"}
    assert all(t >= 0 for t in rec.phase_seconds.values())
    assert sum(rec.phase_seconds.values()) <= rec.wall_seconds


def runaway_engine(**config):
    pos = lattice((8, 8, 8), 3)
    N = len(pos)
    vel = np.zeros((N, 3))
    vel[17, 0] = 100.0  # crosses more than half the box in one step of 0.01
    return Engine(pos, vel, 1.0 / N, 1.0, EngineConfig(n_smooth=32, courant_step=False, accel_step=False, **config))


def test_runaway_particle_stops_the_run_and_keeps_last_good_state():
    eng = runaway_engine(keep_step_start=True)
    before = eng.state()
    with pytest.raises(EngineFault, match=r"particle 17: moved .* more than half the box"):
        eng.step(0.01)
    after = eng.state()
    assert np.array_equal(before["pos"], after["pos"]) and after["time"] == before["time"]


def test_a_fault_without_the_kept_start_leaves_the_state_as_it_failed_and_no_step_after():
    eng = runaway_engine()
    with pytest.raises(EngineFault, match=r"particle 17: moved .* more than half the box"):
        eng.step(0.01)
    assert eng.raw.steps_done == 0 and eng.state()["vel"][17, 0] != 100.0  # the opening kick is in it
    for again in (lambda: eng.step(0.01), eng.compute_density, eng.compute_forces):
        with pytest.raises(EngineFault, match=r"step 1 stopped mid-way and its start was not kept "
                                              r"\(bSphKeepStepStart off\), so the state is mid-step"):
            again()


def test_nan_in_input_is_refused():
    pos = lattice((4, 4, 4), 3)
    pos[5, 1] = np.nan
    with pytest.raises(UserError, match="particle 5 has a NaN"):
        Engine(pos, None, 1.0, 1.0, EngineConfig())


def point_blast(n=16, **config):
    """Energy 1 in the particle nearest the centre of a cold perturbed 16^3 lattice."""
    rng = np.random.default_rng(1)
    pos = lattice((n, n, n), 3) + rng.uniform(-0.05, 0.05, (n ** 3, 3)) / n
    u = np.full(n ** 3, 1e-6)
    u[np.argmin(np.linalg.norm(pos, axis=1))] = n ** 3  # E = m u = 1
    eng = Engine(pos, None, 1.0 / n ** 3, u, EngineConfig(n_smooth=32, alpha=1.0, beta=2.0, eta_courant=0.3, **config))
    t_end = (0.3 / 1.15167) ** 2.5  # the exact shock reaches r = 0.3
    for _ in range(30):
        rec = eng.step(t_end / 30)
    return rec


def test_point_blast_conserves_energy_with_sphtest_steps():
    rec = point_blast()
    assert abs(rec.total - 1.0) < 5e-3


def test_point_blast_with_pkdgrav3_steps_gains_energy():
    """pkdgrav3's rung mapping and own-sound-speed Courant signal: the blast gains energy."""
    rec = point_blast(pkdgrav_steps=True)
    assert rec.total - 1.0 > 0.03


# -- a step stops between substeps, back at its start; a runaway step is a fault ------------------

def tube_engine(**config):
    """A 1D Sod lattice whose steps take several substeps (rungs 0-2)."""
    nl, nr = 160, 20
    x = np.r_[(np.arange(nl) + 0.5) / nl * 0.5 - 0.5, (np.arange(nr) + 0.5) / nr * 0.5]
    u = np.r_[np.full(nl, 1.5), np.full(nr, 1.2)]
    cfg = EngineConfig(dim=1, box=(1.0, 1.0, 1.0), n_smooth=5, **config)
    return Engine(x[:, None], None, np.full(nl + nr, 1.0 / (nl + nr)), u, cfg)


def state(eng) -> dict:
    """Every array the engine exposes (a checkpoint's), in its own order, as bytes: a
    step undone must leave each as the step found it, bit for bit."""
    return {name: np.asarray(getattr(eng.raw, name)).tobytes() for name in CHECKPOINT_ARRAYS}


def assert_same_state(a: dict, b: dict) -> None:
    for name in CHECKPOINT_ARRAYS:
        assert a[name] == b[name], name


def test_a_step_stopped_between_substeps_is_undone_and_then_runs_as_if_never_stopped():
    a, b = tube_engine(keep_step_start=True), tube_engine()
    for eng in (a, b):
        eng.step(0.01)
    before = state(a)
    polls = []
    with pytest.raises(StepInterrupted, match="step 2 interrupted after 1 substeps"):
        a.step(0.01, stop=lambda: polls.append(1) or len(polls) >= 3)
    assert len(polls) == 3 and a.raw.steps_done == 1 and a.time == b.time
    assert_same_state(state(a), before)
    assert b.step(0.01).substeps > 1
    a.step(0.01)
    assert_same_state(state(a), state(b))


def test_the_first_step_stopped_and_run_again_is_the_step_never_stopped():
    """The first step computes the initial forces before its first substep: its saved
    start holds them, so running it again after a stop starts from them."""
    a, b = tube_engine(keep_step_start=True), tube_engine()
    polls = []
    with pytest.raises(StepInterrupted, match="step 1 interrupted after 1 substeps"):
        a.step(0.01, stop=lambda: polls.append(1) or len(polls) >= 3)
    assert a.raw.steps_done == 0 and a.time == b.time
    a.step(0.01)
    b.step(0.01)
    assert_same_state(state(a), state(b))


def press_ctrl_c():
    signal.raise_signal(signal.SIGINT)  # Python's default handler: KeyboardInterrupt
    return False


def test_ctrl_c_inside_a_step_raises_keyboard_interrupt_with_the_step_undone():
    eng = tube_engine(keep_step_start=True)
    eng.step(0.01)
    before = state(eng)
    with pytest.raises(KeyboardInterrupt):
        eng.step(0.01, stop=press_ctrl_c)
    assert eng.raw.steps_done == 1
    assert_same_state(state(eng), before)


def test_without_the_kept_start_a_stop_waits_for_the_steps_end():
    """stop() is not asked: the step runs to its end, as one never asked to stop."""
    a, b = tube_engine(), tube_engine()
    polls = []
    for eng in (a, b):
        eng.step(0.01)
    rec = a.step(0.01, stop=lambda: polls.append(1) or True)
    assert polls == [] and rec.substeps > 1 and a.raw.steps_done == 2
    b.step(0.01)
    assert_same_state(state(a), state(b))


def test_ctrl_c_inside_a_step_without_the_kept_start_leaves_the_engine_refusing_to_go_on():
    """Python's signals are still polled: a step that would never end stops on a Ctrl-C."""
    eng = tube_engine(max_substeps=1 << 40)
    eng.step(0.01)
    ctrl_c = threading.Timer(0.2, os.kill, (os.getpid(), signal.SIGINT))
    ctrl_c.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            eng.step(1e6)
    finally:
        ctrl_c.cancel()
    assert eng.raw.steps_done == 1
    with pytest.raises(EngineFault, match="step: step 2 stopped mid-way"):
        eng.step(0.01)


def test_a_fault_between_steps_leaves_the_state_where_the_last_step_ended():
    """A step's saved start is that step's only: a density pass between steps that
    faults does not take the run back to the start of the step before."""
    eng = tube_engine()
    eng.step(0.01)
    t, pos = eng.time, eng.get("pos")
    eng.raw.mass[0] = np.nan
    with pytest.raises(EngineFault, match="density nan is not positive"):
        eng.compute_density()
    assert eng.raw.steps_done == 1 and eng.time == t and np.array_equal(eng.get("pos"), pos)


def test_a_base_step_beyond_the_substep_bound_is_a_fault_with_its_reason():
    eng = tube_engine(max_substeps=64, keep_step_start=True)
    before = eng.get("pos")
    with pytest.raises(EngineFault) as err:
        eng.step(1e6)
    assert "the base step dDelta = 1e+06 needs more than 64 substeps (iSphMaxSubsteps); expected a dDelta " \
           "nearer the particles' time steps" in str(err.value)
    assert "step 1 (t = " in str(err.value) and "on rung " in str(err.value)
    assert eng.raw.steps_done == 0 and np.array_equal(eng.get("pos"), before)
