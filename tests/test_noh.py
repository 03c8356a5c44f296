"""The Noh implosion: the exact solution's jump conditions, the IC's inflow, the metrics on
known snapshots, and a short real run in which conductivity spreads the wall heating."""
import numpy as np
import pytest

from short_runs import run_particles

from sphtest.engine import EngineConfig
from sphtest.errors import UserError
from sphtest.io import params, scene as scenes, tipsy
from sphtest.problems import common
from sphtest.problems.noh import exact, ic as noh, metrics
from sphtest.scoring.snapshot import OutsideValidity, Particles, particles

CI_GLASS = {"kernel": 1, "n_smooth": 20.0, "steps": 20}


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("gamma", [5 / 3, 1.4, 1.2])
def test_shock_obeys_rankine_hugoniot(dim, gamma):
    """Mass, momentum and energy fluxes through the shock, in its frame, balance."""
    sol = exact.noh(dim, gamma)
    t = 0.7
    r_s = sol.shock_radius(t)
    rho1, w1 = float(sol.rho_pre(r_s, t)), sol.v0 + sol.shock_speed       # inflow seen from the shock
    rho2, w2, P2 = sol.rho_post, sol.shock_speed, sol.p_post
    assert rho1 * w1 == pytest.approx(rho2 * w2, rel=1e-12)
    assert rho1 * w1 ** 2 == pytest.approx(P2 + rho2 * w2 ** 2, rel=1e-12)
    h2 = gamma / (gamma - 1) * P2 / rho2
    assert 0.5 * w1 ** 2 == pytest.approx(h2 + 0.5 * w2 ** 2, rel=1e-12)   # cold gas: enthalpy 0 ahead


def test_standard_values_in_two_and_three_dimensions():
    two, three = exact.noh(2), exact.noh(3)
    assert (two.rho_post, two.p_post, three.rho_post, three.p_post) == pytest.approx((16, 16 / 3, 64, 64 / 3))
    assert two.shock_radius(0.6) == pytest.approx(0.2)
    out = two.profile(np.array([0.1, 0.3]), 0.6)
    assert out["rho"] == pytest.approx([16.0, 3.0]) and out["v"] == pytest.approx([0.0, -1.0])
    assert out["A"][0] == pytest.approx(two.p_post / 16 ** (5 / 3))


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    folder = tmp_path_factory.mktemp("noh")
    ic = noh.make_noh(2, 48, cache=folder / "glasses", glass_options=CI_GLASS)
    return ic, common.write_ic(folder / "noh", ic)


def test_ic_streams_inward_at_unit_speed_at_one_cold_pressure(small):
    ic, files = small
    snap = tipsy.read(files.tipsy)
    scene = scenes.load_scene(files.json)
    p = particles(snap, scene)
    r = np.hypot(p.pos[:, 0], p.pos[:, 1])
    vr = np.sum(p.vel[:, :2] * p.pos[:, :2], axis=1) / r
    np.testing.assert_allclose(vr, -1.0, atol=1e-6)
    np.testing.assert_allclose(np.hypot(p.vel[:, 0], p.vel[:, 1]), 1.0, atol=1e-6)
    np.testing.assert_allclose(p.P, noh.P0, rtol=1e-6)
    assert np.sum(p.mass) == pytest.approx(4.0, rel=1e-6) and abs(np.mean(p.rho) - 1) < 0.01
    kinetic = 0.5 * np.sum(p.mass * np.sum(p.vel ** 2, axis=1))
    assert scene["kinetic0"] == pytest.approx(kinetic, rel=1e-12)
    assert scene["thermal0"] == pytest.approx(np.sum(p.mass * p.u), rel=1e-6)
    loaded = params.load(files.par)
    assert loaded["dxPeriod"] == 2.0 and loaded["nSteps"] * loaded["dDelta"] == pytest.approx(0.6)
    assert loaded["iSphDimension"] == 2 and "dKpcUnit" not in loaded.explicit()


def test_noh_has_no_1d_preset_dimension():
    with pytest.raises(UserError, match="noh: --dim 1; expected 2 or 3"):
        noh.noh_layout(1, 16)


def _exact_snapshot(dim=2, n=160, t=0.6, wall=0.0):
    """A lattice in [-1, 1)^dim carrying the exact density, entropy and velocity at ``t``;
    ``wall`` > 0 plants wall heating: the 20 nearest the centre at rho (1 - wall), A (1 + 4 wall)."""
    sol = exact.noh(dim)
    x = -1.0 + (np.arange(n) + 0.5) * 2.0 / n
    grid = np.meshgrid(*([x] * dim), indexing="ij")
    pos = np.zeros((n ** dim, 3))
    pos[:, :dim] = np.column_stack([g.ravel() for g in grid])
    r = np.linalg.norm(pos, axis=1)
    out = sol.profile(r, t)
    rho = out["rho"].copy()
    A = np.where(r < sol.shock_radius(t), sol.entropy_post, 1e-6)
    if wall:
        near = np.argsort(r)[:20]
        rho[near] *= 1 - wall
        A[near] *= 1 + 4 * wall
    P = A * rho ** (5 / 3)
    mass = np.full(len(r), 2.0 ** dim / len(r))
    h = 1.26 * (mass / rho) ** (1 / dim)
    vel = np.zeros_like(pos)
    vel[:, :dim] = np.where(r[:, None] < sol.shock_radius(t), 0.0, -pos[:, :dim] / np.maximum(r, 1e-12)[:, None])
    p = Particles(pos=pos, vel=vel, mass=mass, rho=rho, u=P / (2 / 3 * rho), P=P, h=h)
    scene = {"dim": dim, "gamma": 5 / 3, "box": [2.0] * dim + [0.0] * (3 - dim), "rho0": 1.0, "v0": 1.0,
             "p0": 0.0, "centre": [0.0, 0.0, 0.0], "n_smooth": 20,
             "kinetic0": float(np.sum(mass * 0.5 * np.sum(vel ** 2, axis=1))),
             "thermal0": float(np.sum(mass * P / (2 / 3 * rho)))}
    return p, scene


def test_exact_implosion_scores_no_error_and_planted_wall_heating_its_size():
    p, scene = _exact_snapshot()
    s = metrics.score(p, scene, 0.6)
    m = s.metrics
    assert abs(m["plateau_rho_err"]) < 1e-12 and abs(m["centre_rho_dip"]) < 1e-12
    assert abs(m["centre_entropy_excess"]) < 1e-12 and abs(m["energy_err"]) < 1e-12
    assert abs(m["shock_radius_err"]) < s.details["bin_width"] / 0.2      # within a bin of r_s
    assert m["L1_rho_radial"] < 0.01
    p, scene = _exact_snapshot(wall=0.5)
    m = metrics.score(p, scene, 0.6).metrics
    assert m["centre_rho_dip"] == pytest.approx(0.5, rel=1e-9)
    assert m["centre_entropy_excess"] == pytest.approx(2.0, rel=1e-9)


def test_thin_shocked_region_is_not_judged_and_late_snapshots_are_outside():
    p, scene = _exact_snapshot(n=40)       # r_s = 0.2 is 3 h of the shocked gas's spacing
    s = metrics.score(p, scene, 0.6)
    assert s.metrics["plateau_rho"] is None and "no plateau" in s.details["unmeasurable"]["centre_entropy_excess"]
    p, scene = _exact_snapshot()
    with pytest.raises(OutsideValidity, match="faces disturb the inflow"):
        metrics.score(p, scene, 0.74)


def test_conductivity_spreads_the_wall_heating(small):
    """The 48^2 implosion to t = 0.6: without conductivity the centre's entropy is far above the plateau's."""
    ic, files = small
    scene = scenes.load_scene(files.json)
    p = particles(tipsy.read(files.tipsy), scene)
    excess = {}
    for conductivity in (0.0, 1.0):
        cfg = EngineConfig(dim=2, box=(2.0, 2.0, 0.0), kernel=0, n_smooth=20.0, alpha=1.0, beta=2.0,
                           conductivity=conductivity, eta_courant=0.3, threads=1)
        run, rec, _ = run_particles(p, scene, cfg, 60, 0.01)
        assert rec.total == pytest.approx(scene["kinetic0"] + scene["thermal0"], rel=2e-3)
        s = metrics.score(run, scene, 0.6)
        assert s.metrics["plateau_rho_err"] == pytest.approx(-0.12, abs=0.06)
        excess[conductivity] = s.metrics["centre_entropy_excess"]
    assert excess[0.0] > 2.0 > excess[1.0] > 0.0
