"""The symmetric force pass (cpp/force_blocks.hpp, cpp/forces.cpp): with every particle
active, each pair is evaluated once, by the particle with the larger support, and its terms
are added to both, block by block, each after its neighbours of earlier colours. It must
give what each particle's own sum gives, to round-off, count the same interactions, give
the same bits on any number of threads, and its serial tail (supports too large for the
blocks) must do the same."""
import numpy as np
import pytest

from sphtest.engine import Engine, EngineConfig
from test_engine_forces import assert_matches, random_gas
from test_engine_rungs import hot_spot_gas


def rarefied_1d(seed, n_dense, n_thin):
    """A 1D gas with a stretch at a fifth of the density or less: supports there exceed what the
    blocks hold, so the pass's serial tail handles them."""
    rng = np.random.default_rng(seed)
    pos = np.zeros((n_dense + n_thin, 3))
    pos[:n_dense, 0] = np.sort(rng.uniform(-0.5, 0.3, n_dense))
    pos[n_dense:, 0] = np.linspace(0.3, 0.5, n_thin, endpoint=False) + 0.1 / n_thin
    vel = np.zeros_like(pos)
    vel[:, 0] = rng.normal(0, 0.3, len(pos))
    mass = np.full(len(pos), 1.0 / len(pos))
    u = rng.uniform(0.5, 2.0, len(pos))
    return pos, vel, mass, u


@pytest.mark.parametrize("kernel,isentropic,balsara,conductivity",
                         [(0, True, False, 0.0), (0, False, True, 0.5), (3, False, False, 0.5), (1, True, True, 0.0)])
def test_symmetric_pass_equals_all_pairs_reference(kernel, isentropic, balsara, conductivity):
    """A 1D random gas (the reference is all pairs at once): accelerations, du/dt and the
    Courant signal of every particle as the all-pairs sums give them."""
    cfg = EngineConfig(dim=1, kernel=kernel, n_smooth=6.0, alpha=1.3, beta=2.6, isentropic=isentropic,
                       balsara=balsara, conductivity=conductivity)
    pos, vel, mass, u = random_gas(3, 1, 400, cfg.box)
    eng = Engine(pos, vel[:, :1], mass, u, cfg)
    eng.compute_forces()
    assert eng.raw.symmetric_force_passes == 1
    assert_matches(eng, cfg)


@pytest.mark.parametrize("pkdgrav_steps", [False, True])
@pytest.mark.parametrize("isentropic,balsara,conductivity", [(True, False, 0.0), (False, True, 0.5)])
def test_symmetric_pass_equals_per_particle_pass(pkdgrav_steps, isentropic, balsara, conductivity):
    """Every pair setting, pkdgrav3's own-sound-speed Courant signal among them (which the
    all-pairs reference does not model): the two passes agree to round-off."""
    out = {}
    for symmetric in (True, False):
        cfg = EngineConfig(dim=1, kernel=0, n_smooth=6.0, alpha=1.3, beta=2.6, isentropic=isentropic,
                           balsara=balsara, conductivity=conductivity, pkdgrav_steps=pkdgrav_steps,
                           symmetric_forces=symmetric)
        pos, vel, mass, u = random_gas(8, 1, 400, cfg.box)
        eng = Engine(pos, vel[:, :1], mass, u, cfg)
        eng.compute_forces()
        assert eng.raw.symmetric_force_passes == (1 if symmetric else 0)
        out[symmetric] = {name: np.array(getattr(eng.raw, name)) for name in ("acc", "dent", "dt_courant", "dt_accel")}
    for name, x in out[True].items():
        y = out[False][name]
        assert np.max(np.abs(x - y)) <= 1e-12 * np.max(np.abs(y)), name


def test_three_colour_blocks_equal_all_pairs_reference():
    """A thin 3D tube: two colours give too few blocks along it, three give twice as many,
    each reaching a whole block; the sums are still every pair's, once."""
    box = (1.0, 0.1, 0.1)
    cfg = EngineConfig(dim=3, box=box, kernel=0, n_smooth=16.0, alpha=1.0, beta=2.0, threads=2)
    pos, vel, mass, u = random_gas(5, 3, 1500, box)
    eng = Engine(pos, vel, mass, u, cfg)
    eng.compute_forces()
    assert eng.raw.symmetric_force_passes == 1 and eng.raw.symmetric_three_colour_passes == 1
    assert eng.raw.symmetric_tail_particles == 0
    assert eng.raw.force_plan_unordered_conflicts() == 0
    assert_matches(eng, cfg)


def test_serial_tail_equals_all_pairs_reference():
    cfg = EngineConfig(dim=1, kernel=0, n_smooth=6.0, alpha=1.0, beta=2.0, isentropic=False)
    pos, vel, mass, u = rarefied_1d(4, 400, 12)
    eng = Engine(pos, vel[:, :1], mass, u, cfg)
    eng.compute_forces()
    assert eng.raw.symmetric_force_passes == 1
    assert eng.raw.symmetric_tail_particles >= 6  # most of the thin stretch
    assert_matches(eng, cfg)


def run(pos, vel, mass, u, cfg, steps):
    eng = Engine(pos, vel, mass, u, cfg)
    return eng, [eng.step(0.01) for _ in range(steps)]


@pytest.mark.parametrize("dim,n,box,steps", [(2, 6000, (1.0, 1.0, 1.0), 3), (3, 24000, (1.0, 1.0, 1.0), 3),
                                            (3, 6000, (1.0, 0.1, 0.1), 1)])
def test_symmetric_pass_follows_per_particle_pass_through_steps(dim, n, box, steps):
    """Block steps with a hot spot (rungs, wake-ups, full substeps inside a base step): the
    runs stay equal to round-off, on the same rungs, with the same interactions counted.
    (The thin tube's blocks have three colours; its one step is 426 substeps.)"""
    pos, vel, mass, u = hot_spot_gas(2, n, box)
    pos[:, dim:] = vel[:, dim:] = 0.0
    runs = []
    for symmetric in (True, False):
        cfg = EngineConfig(dim=dim, box=box, kernel=0, n_smooth=16.0, alpha=1.0, beta=2.0, threads=2,
                           symmetric_forces=symmetric)
        runs.append(run(pos, vel[:, :dim], mass, u, cfg, steps))
    (a, ra), (b, rb) = runs
    # (Later passes may find supports grown too large for enough blocks: per particle then.)
    assert a.raw.symmetric_force_passes >= 2 and b.raw.symmetric_force_passes == 0
    if box[1] < 1.0:  # (the small 2D run's grid takes three colours at times too)
        assert a.raw.symmetric_three_colour_passes > 0
    assert max(len(r.rung_histogram) for r in ra) > 1
    assert [r.rung_histogram for r in ra] == [r.rung_histogram for r in rb]
    assert [r.force_interactions for r in ra] == [r.force_interactions for r in rb]
    for name in ("pos", "vel", "rho", "fball", "u"):
        x, y = a.get(name), b.get(name)
        assert np.max(np.abs(x - y)) <= 1e-11 * np.max(np.abs(x)), name


@pytest.mark.parametrize("n,box,three_colours", [(24000, (1.0, 1.0, 1.0), False), (6000, (1.0, 0.1, 0.1), True)])
def test_symmetric_pass_gives_the_same_bits_on_one_two_and_three_threads(n, box, three_colours):
    """Each block runs on one thread, after its neighbours of earlier colours, so every
    particle's terms are added in one order whatever the threads. A thin tube's grid gives
    too few blocks with two colours, and three colours along its length."""
    pos, vel, mass, u = hot_spot_gas(6, n, box)
    runs = []
    for threads in (1, 2, 3):
        cfg = EngineConfig(dim=3, box=box, kernel=0, n_smooth=16.0, alpha=1.0, beta=2.0, threads=threads)
        runs.append(run(pos, vel, mass, u, cfg, 2)[0])
    assert all(e.raw.symmetric_force_passes >= 2 for e in runs)
    assert all((e.raw.symmetric_three_colour_passes == e.raw.symmetric_force_passes) == three_colours for e in runs)
    # Every two blocks that may add to one particle are ordered (a race here changes no bits
    # that three runs would show, so the plan itself is checked).
    assert all(e.raw.force_plan_unordered_conflicts() == 0 for e in runs)
    for name in ("pos", "vel", "rho", "fball", "u"):
        first = runs[0].get(name)
        for other in runs[1:]:
            assert np.array_equal(first, other.get(name)), name
