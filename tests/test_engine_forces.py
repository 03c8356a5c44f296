"""The engine's force pass against an O(N^2) numpy evaluation of the same equations.

Every engine optimisation (neighbour lists, packed particle records, kernel
templates, the order of sums) must leave the result equal to this reference to
round-off: a missed or doubled pair, a wrong image or a wrong term shows here.
"""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sphtest import _engine
from sphtest.engine import Engine, EngineConfig


def reference(raw, cfg: EngineConfig):
    """acc, dent, divv, curlv, dt_courant of every particle (internal order), all pairs in numpy."""
    dim, kernel = cfg.dim, cfg.kernel
    pos, vel = np.array(raw.pos), np.array(raw.vel)
    m, rho, H, omega = (np.array(getattr(raw, k)) for k in ("mass", "rho", "fball", "omega"))
    P, c, u, bal = (np.array(getattr(raw, k)) for k in ("pressure", "sound", "u", "balsara"))
    L = np.asarray(cfg.box[:dim], dtype=float)
    d = pos[:, None, :] - pos[None, :, :]
    d[..., :dim] -= L * np.rint(d[..., :dim] / L)
    r = np.sqrt((d ** 2).sum(-1))
    n = len(m)
    # grad_i W(r_ij, H_i) = gi[i, j] * d[i, j]; zero beyond the support and for r = 0.
    gi = np.zeros((n, n))
    for i in range(n):
        nz = r[i] > 0
        gi[i, nz] = _engine.kernel_dwdr(kernel, dim, np.ascontiguousarray(r[i, nz]), H[i]) / r[i, nz]
    gj = gi.T
    dv = vel[:, None, :] - vel[None, :, :]          # v_i - v_j
    vdotr = (dv * d).sum(-1)
    hbar = 0.25 * (H[:, None] + H[None, :])
    with np.errstate(invalid="ignore", divide="ignore"):
        mu = np.where(vdotr < 0, hbar * vdotr / (r ** 2 + 0.01 * hbar ** 2), 0.0)
    rhobar = 0.5 * (rho[:, None] + rho[None, :])
    visc = (-cfg.alpha * 0.5 * (c[:, None] + c[None, :]) * mu + cfg.beta * mu ** 2) / rhobar
    if cfg.balsara:
        visc *= 0.5 * (bal[:, None] + bal[None, :])
    A = P / (omega * rho ** 2)
    gbar = 0.5 * (gi + gj)
    coef = -m[None, :] * (A[:, None] * gi + A[None, :] * gj + visc * gbar)
    acc = (coef[..., None] * d).sum(1)
    du = (0.5 * m[None, :] * visc * vdotr * gbar)
    if not cfg.isentropic:
        du += m[None, :] * A[:, None] * vdotr * gi
    if cfg.conductivity > 0:
        vsig = np.sqrt(np.abs(P[:, None] - P[None, :]) / rhobar)
        du += m[None, :] * cfg.conductivity * vsig * (u[:, None] - u[None, :]) / rhobar * (gbar * r)
    du = du.sum(1)
    g = cfg.gamma
    dent = du if not cfg.isentropic else du * (g - 1) / rho ** (g - 1)
    # Velocity divergence and curl with the particle's own support.
    w = m[None, :] * gi
    divv = (w * (-(dv * d).sum(-1))).sum(1) / (rho * omega)
    curl = (w[..., None] * np.cross(-dv, d)).sum(1)
    curlv = np.sqrt((curl ** 2).sum(-1)) / (rho * omega)
    # Courant: the largest pair signal over the pairs within either support.
    inside = (r > 0) & ((r < H[:, None]) | (r < H[None, :]))
    signal = (1 + 0.6 * cfg.alpha) * np.maximum(c[:, None], c[None, :]) - 0.6 * cfg.beta * mu
    max_signal = np.maximum((1 + 0.6 * cfg.alpha) * c, np.where(inside, signal, -np.inf).max(1))
    dt_courant = cfg.eta_courant * 0.5 * H / max_signal
    return {"acc": acc, "dent": dent, "divv": divv, "curlv": curlv, "dt_courant": dt_courant}


def random_gas(seed, dim, n, box):
    rng = np.random.default_rng(seed)
    pos = np.zeros((n, 3))
    vel = np.zeros((n, 3))
    for k in range(dim):
        pos[:, k] = (rng.random(n) - 0.5) * box[k]
        vel[:, k] = rng.normal(0, 0.3, n)
    mass = rng.uniform(0.5, 1.5, n) / n
    u = rng.uniform(0.5, 2.0, n)
    return pos, vel, mass, u


def assert_matches(eng, cfg):
    raw = eng.raw
    ref = reference(raw, cfg)
    acc = np.array(raw.acc)
    scale = np.abs(ref["acc"]).max()
    assert np.abs(acc - ref["acc"]).max() <= 1e-11 * scale
    dent = np.array(raw.dent)
    assert np.abs(dent - ref["dent"]).max() <= 1e-11 * np.abs(ref["dent"]).max()
    for name in ("divv", "curlv"):
        got = np.array(getattr(raw, name))
        assert np.abs(got - ref[name]).max() <= 1e-11 * np.abs(ref[name]).max(), name
    assert np.allclose(np.array(raw.dt_courant), ref["dt_courant"], rtol=1e-12, atol=0)


@settings(max_examples=20, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    dim=st.sampled_from([1, 2, 3]),
    thin=st.sampled_from([1.0, 0.5, 0.25]),
    kernel=st.sampled_from([0, 1, 2, 3]),
    isentropic=st.booleans(),
    balsara=st.booleans(),
    conductivity=st.sampled_from([0.0, 0.5]),
    simd=st.booleans(),
)
def test_forces_equal_all_pairs_reference(seed, dim, thin, kernel, isentropic, balsara, conductivity, simd):
    """Random positions, velocities, masses and energies; thin boxes walk whole axes per pair;
    the vector kernels (where the CPU has them) and the scalar loops alike."""
    box = (1.0, thin, thin)
    n = {1: 60, 2: 250, 3: 500}[dim]
    cfg = EngineConfig(dim=dim, box=box, kernel=kernel, n_smooth={1: 6.0, 2: 18.0, 3: 40.0}[dim],
                       alpha=1.3, beta=2.6, isentropic=isentropic, balsara=balsara, conductivity=conductivity,
                       simd=simd)
    pos, vel, mass, u = random_gas(seed, dim, n, box)
    eng = Engine(pos, vel[:, :dim], mass, u, cfg)
    try:
        eng.compute_forces()
    except Exception as err:  # too few particles across a thin box: refused, not wrong
        assert "half the box" in str(err)
        return
    assert_matches(eng, cfg)


@pytest.mark.parametrize("threads", [1, 2])
def test_forces_after_steps_with_rungs_equal_reference(threads):
    """After a few block-stepped base steps (particles re-sorted, lists renumbered) a fresh
    force pass still equals the reference: nothing stale survives a step."""
    cfg = EngineConfig(dim=3, box=(1.0, 0.5, 0.5), kernel=0, n_smooth=32.0, alpha=1.0, beta=2.0,
                       threads=threads)
    pos, vel, mass, u = random_gas(7, 3, 2000, cfg.box)
    u[np.argsort((pos ** 2).sum(1))[:10]] *= 200.0  # a hot spot puts its neighbours on higher rungs
    eng = Engine(pos, vel, mass, u, cfg)
    rungs = set()
    for _ in range(3):
        rec = eng.step(0.01)
        rungs.add(len(rec.rung_histogram))
    assert max(rungs) > 1  # the block steps were exercised
    eng.compute_forces()
    sub = EngineConfig(**{**cfg.__dict__})
    assert_matches(eng, sub)


@pytest.mark.parametrize("kernel", [0, 3])
def test_vector_and_scalar_kernels_agree_over_steps(kernel):
    """Block-stepped runs with the vector kernels and with the scalar loops stay equal
    to round-off: the two are the same equations, summed in another order."""
    cfg = EngineConfig(dim=3, box=(1.0, 0.5, 0.5), kernel=kernel, n_smooth=32.0, alpha=1.0, beta=2.0)
    pos, vel, mass, u = random_gas(11, 3, 3000, cfg.box)
    u[np.argsort((pos ** 2).sum(1))[:10]] *= 200.0
    runs = []
    for simd in (True, False):
        eng = Engine(pos, vel, mass, u, EngineConfig(**{**cfg.__dict__, "simd": simd}))
        recs = [eng.step(0.01) for _ in range(3)]
        runs.append((eng, recs))
    (a, ra), (b, rb) = runs
    assert [r.rung_histogram for r in ra] == [r.rung_histogram for r in rb]
    for name in ("pos", "vel", "rho", "fball", "u"):
        x, y = a.get(name), b.get(name)
        assert np.max(np.abs(x - y)) <= 1e-11 * np.max(np.abs(x)), name


def test_cells_kept_across_substeps_give_the_rebuilt_result():
    """Substeps that keep an earlier substep's cell list (particles drifting within the
    skin, searches widened by it) find the same neighbours as rebuilding every substep:
    the runs agree to round-off through block steps with a hot spot."""
    cfg = EngineConfig(dim=3, box=(1.0, 0.5, 0.5), kernel=0, n_smooth=32.0, alpha=1.0, beta=2.0)
    pos, vel, mass, u = random_gas(5, 3, 3000, cfg.box)
    vel *= 5.0  # fast enough to cross cells within a base step
    u[np.argsort((pos ** 2).sum(1))[:10]] *= 300.0
    runs = []
    for skin in (1.0, 0.0):  # a whole cell of drift (not the default quarter): every margin matters
        eng = Engine(pos, vel, mass, u, EngineConfig(**{**cfg.__dict__, "cell_skin": skin}))
        recs = [eng.step(0.01) for _ in range(4)]
        runs.append((eng, recs))
    (a, ra), (b, rb) = runs
    assert max(r.substeps for r in ra) >= 4  # partial substeps happened
    assert [r.rung_histogram for r in ra] == [r.rung_histogram for r in rb]
    assert [r.particle_updates for r in ra] == [r.particle_updates for r in rb]
    for name in ("pos", "vel", "rho", "fball", "u"):
        x, y = a.get(name), b.get(name)
        assert np.max(np.abs(x - y)) <= 1e-11 * np.max(np.abs(x)), name
