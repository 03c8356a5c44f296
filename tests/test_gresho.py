"""The Gresho-Chan vortex: the exact flow, the IC's equilibrium, the metrics on known
snapshots, and a short real run in which constant viscosity damps the vortex."""
import json
import math

import numpy as np
import pytest

from short_runs import run_particles

from sphtest.engine import EngineConfig
from sphtest.errors import UserError
from sphtest.io import params, scene as scenes, tipsy
from sphtest.problems import common
from sphtest.problems.gresho import exact, ic as gresho, metrics
from sphtest.scoring.snapshot import particles

FAST_GLASS = {"steps": 20}


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """A 24^2 vortex (a 24^2 glass relaxed for 20 steps) written as its IC triple."""
    folder = tmp_path_factory.mktemp("gresho")
    ic = gresho.make_gresho(2, 24, cache=folder / "glasses", glass_options={"kernel": 2, "n_smooth": 40.0, **FAST_GLASS})
    files = common.write_ic(folder / "gresho", ic)
    return ic, files


def test_pressure_balances_the_centrifugal_force_and_is_continuous():
    r = np.linspace(0.01, 0.6, 2000)
    dr = 1e-6
    dPdr = (exact.pressure(r + dr) - exact.pressure(r - dr)) / (2 * dr)
    away = (np.abs(r - 0.2) > 2e-6) & (np.abs(r - 0.4) > 2e-6)
    np.testing.assert_allclose(dPdr[away], (exact.RHO * exact.v_phi(r) ** 2 / r)[away], rtol=1e-6, atol=1e-6)
    for edge in (0.2, 0.4):
        assert exact.pressure(edge - 1e-12) == pytest.approx(exact.pressure(edge + 1e-12), abs=1e-9)
    assert exact.pressure(0.0) == 5.0 and exact.pressure(0.7) == pytest.approx(3 + 4 * math.log(2))


def test_kinetic_energy_is_the_integral_of_the_profile():
    r = np.linspace(0.0, 0.5, 200001)
    numeric = np.trapezoid(0.5 * exact.v_phi(r) ** 2 * 2 * np.pi * r, r)
    assert exact.kinetic_energy() == pytest.approx(numeric, rel=1e-6)
    assert exact.kinetic_energy() == pytest.approx(np.pi / 37.5)


def test_velocity_is_azimuthal_with_the_profile():
    rng = np.random.default_rng(3)
    pos = rng.uniform(-0.5, 0.5, (500, 2))
    r, vphi, vr = exact.azimuthal(pos, exact.velocity(pos))
    np.testing.assert_allclose(vphi, exact.v_phi(r), atol=1e-14)
    np.testing.assert_allclose(vr, 0.0, atol=1e-14)


def test_ic_is_in_pressure_equilibrium_particle_by_particle(small):
    ic, files = small
    snap = tipsy.read(files.tipsy)
    scene = scenes.load_scene(files.json)
    p = particles(snap, scene)
    r = np.hypot(p.pos[:, 0], p.pos[:, 1])
    # P_i = (gamma - 1) rho_i u_i from the file (float32) is the exact P(r_i).
    np.testing.assert_allclose(p.P, exact.pressure(r), rtol=3e-7)
    _, vphi, vr = exact.azimuthal(p.pos, p.vel)
    np.testing.assert_allclose(vphi, exact.v_phi(r), atol=2e-7)
    np.testing.assert_allclose(vr, 0.0, atol=2e-7)
    assert np.sum(p.mass) == pytest.approx(1.0, rel=1e-6) and np.ptp(p.mass) == 0
    assert abs(np.mean(p.rho) - 1.0) < 0.01 and np.std(p.rho) < 0.01
    assert scene["kinetic0"] == pytest.approx(0.5 * np.sum(p.mass * np.sum(p.vel ** 2, axis=1)), rel=1e-12)
    # The sampled vortex holds the continuum's kinetic energy to the glass's sampling error.
    assert scene["kinetic0"] == pytest.approx(exact.kinetic_energy(), rel=0.03)


def test_ic_parameters_are_the_problem_run_in_dimensionless_units(small):
    ic, files = small
    loaded = params.load(files.par)
    assert loaded["iKernelType"] == 2 and loaded["nSmooth"] == 40 and loaded["bSphBalsara"] is True
    assert loaded["iSphDimension"] == 2 and loaded["nSteps"] * loaded["dDelta"] == pytest.approx(1.0)
    assert "dKpcUnit" not in loaded.explicit() and loaded["dGasConst"] == 1.0
    assert json.loads(files.json.read_text())["units"]["kpc_unit"] is None


def test_gresho_is_two_dimensional_only():
    with pytest.raises(UserError, match="gresho: --dim 3; expected 2"):
        gresho.gresho_layout(3, 16)


def _scene_and_particles(small, vel_factor=1.0, radial=0.0):
    ic, files = small
    snap = tipsy.read(files.tipsy)
    scene = scenes.scene_for_snapshot(snap, scenes.load_scene(files.json), files.tipsy)
    p = particles(snap, scene)
    r = np.hypot(p.pos[:, 0], p.pos[:, 1])
    rhat = p.pos[:, :2] / np.where(r > 0, r, 1.0)[:, None]
    p.vel[:, :2] = p.vel[:, :2] * vel_factor + radial * rhat
    return scene, p


def test_exact_flow_scores_zero(small):
    scene, p = _scene_and_particles(small)
    s = metrics.score(p, scene, 1.0)
    assert s.metrics["L1_vphi_binned"] < 1e-6 and s.metrics["L1_vphi"] < 1e-6
    assert abs(s.metrics["kinetic_energy_loss"]) < 1e-6 and s.metrics["vr_rms"] < 1e-6


def test_a_slowed_vortex_scores_its_slowdown(small):
    scene, p = _scene_and_particles(small, vel_factor=0.9, radial=0.05)
    s = metrics.score(p, scene, 1.0)
    r = np.hypot(p.pos[:, 0], p.pos[:, 1])
    inside = r < 0.5
    prof = metrics.vortex_profile(r[inside], exact.v_phi(r[inside]))
    want = 0.1 * np.nanmean(prof["exact_mean"][prof["count"] > 0])
    assert s.metrics["L1_vphi_binned"] == pytest.approx(want, rel=1e-5)
    assert s.metrics["vr_rms"] == pytest.approx(0.05, rel=1e-5)
    kinetic = 0.5 * np.sum(p.mass * np.sum(p.vel[:, :2] ** 2, axis=1))
    assert s.metrics["kinetic_energy_loss"] == pytest.approx(1 - kinetic / scene["kinetic0"], rel=1e-9)
    assert 0.1 < s.metrics["kinetic_energy_loss"] < 0.2   # 1 - 0.81 less what the radial motion adds


def test_a_core_inside_one_kernel_is_not_judged(small):
    scene, p = _scene_and_particles(small)
    p.h[:] = 0.15                    # the peak at 0.2 = 1.3 h
    s = metrics.score(p, scene, 1.0)
    assert s.metrics["L1_vphi_binned"] is None and "inside one kernel support" in \
        s.details["unmeasurable"]["L1_vphi_binned"]
    assert s.details["resolution"]["vortex"] == pytest.approx(0.2 / 0.15)


def test_constant_viscosity_damps_the_vortex_more_than_balsara(small):
    """20 base steps (t = 0.2) on the 24^2 vortex: the shear's viscosity takes kinetic energy."""
    ic, files = small
    scene = scenes.load_scene(files.json)
    p = particles(tipsy.read(files.tipsy), scene)
    loss = {}
    for balsara in (False, True):
        cfg = EngineConfig(dim=2, box=(1.0, 1.0, 0.0), kernel=2, n_smooth=40.0, alpha=1.0, beta=2.0,
                           balsara=balsara, eta_courant=0.3, threads=1)
        run, rec, e0 = run_particles(p, scene, cfg, 20, 0.01)
        assert rec.total == pytest.approx(e0, rel=1e-4)     # the heat is where the kinetic energy went
        loss[balsara] = metrics.score(run, scene, 0.2).metrics["kinetic_energy_loss"]
    assert loss[False] > 2.0 * loss[True] > 0.0
    assert loss[False] > 0.1


def test_a_dimension_the_problem_lacks_is_one_line_not_a_key_error():
    from sphtest.problems import presets
    with pytest.raises(UserError, match="ic gresho: --dim 3: gresho has no 3D setup; expected --dim 2"):
        presets.resolve("gresho", "ci", dim=3)
