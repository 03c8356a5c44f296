"""Kelvin-Helmholtz: McNally's band, its linear theory, the IC, the metrics on known
snapshots, and a short real run in which constant viscosity on the shear stops the mode."""
import math

import numpy as np
import pytest

from short_runs import run_particles

from sphtest.engine import EngineConfig
from sphtest.errors import UserError
from sphtest.io import params, scene as scenes, tipsy
from sphtest.problems import common
from sphtest.problems.kh import exact, ic as kh, metrics, mixing
from sphtest.scoring.snapshot import particles


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """A 32^2 band (a 32^2 glass relaxed for 20 steps) written as its IC triple."""
    folder = tmp_path_factory.mktemp("kh")
    ic = kh.make_kh(2, 32, cache=folder / "glasses", glass_options={"kernel": 2, "n_smooth": 40.0, "steps": 20})
    files = common.write_ic(folder / "kh", ic)
    snap = tipsy.read(files.tipsy)
    scene = scenes.scene_for_snapshot(snap, scenes.load_scene(files.json), files.tipsy)
    return ic, files, scene, particles(snap, scene)


def test_band_is_mcnallys_profile_continuous_with_its_slope():
    y = np.array([0.0, 0.5, -0.5, 0.25, -0.25])
    np.testing.assert_allclose(exact.density(y), [2.0 - 0.5 * math.exp(-10), 1.0 + 0.5 * math.exp(-10),
                                                  1.0 + 0.5 * math.exp(-10), 1.5, 1.5], atol=1e-12)
    np.testing.assert_allclose(exact.shear_velocity(y)[[0, 1, 3]], [-0.5 + 0.5 * math.exp(-10),
                                                                   0.5 - 0.5 * math.exp(-10), 0.0], atol=1e-12)
    for edge in (0.25, -0.25):
        e = 1e-7
        below, above = exact.density([edge - e, edge + e])
        assert below == pytest.approx(above, abs=1e-5)
        slope = (exact.density([edge + 2 * e, edge + e]) - exact.density([edge - e, edge - 2 * e])) / e
        assert slope[0] == pytest.approx(slope[1], rel=1e-3)     # no kink at the interface
    assert abs(exact.density(0.25 - 0.1) - 2.0) < 0.01 and abs(exact.density(0.4) - 1.0) < 0.01


def test_linear_growth_rate_of_the_standard_band():
    # 2.832 on 256 and 512 heights (module docstring); 128 is within 0.2 %.
    assert exact.growth_rate() == pytest.approx(2.832, rel=2e-3)


def test_linear_growth_is_galilean_and_needs_the_shear():
    moving = {**exact.STANDARD, "u1": 0.8, "u2": -0.2}
    assert exact.growth_rate(moving) == pytest.approx(exact.growth_rate(), rel=1e-6)
    still = {**exact.STANDARD, "u1": 0.0, "u2": 0.0}
    assert exact.growth_rate(still) < 1e-8


def test_thinner_incompressible_layers_approach_the_vortex_sheet():
    sheet = exact.K * 1.0 * math.sqrt(2.0) / 3.0      # k dU sqrt(rho1 rho2) / (rho1 + rho2) = 5.92
    rates = [exact.growth_rate({**exact.STANDARD, "width": w, "P0": 1e4}) for w in (0.04, 0.02, 0.01)]
    assert rates[0] < rates[1] < rates[2] < sheet
    assert rates[2] > 0.7 * sheet


def test_linear_amplitude_starts_at_the_seed_then_grows_at_the_rate():
    assert exact.linear_amplitude(0.0) == pytest.approx(exact.SEED, rel=1e-10)
    M = exact.linear_amplitude(np.array([0.3, 1.0, 1.5]))
    assert M[0] < 0.85 * exact.SEED                    # the seed is no eigenmode: it first decays
    assert math.log(M[2] / M[1]) / 0.5 == pytest.approx(exact.growth_rate(), rel=0.02)


def test_ic_is_the_band_by_mass_at_one_pressure(small):
    ic, files, scene, p = small
    y = p.pos[:, 1]
    np.testing.assert_allclose(p.mass, exact.density(y) / 32 ** 2, rtol=1e-6)
    np.testing.assert_allclose(p.P, 2.5, rtol=3e-7)
    np.testing.assert_allclose(p.vel[:, 0], exact.shear_velocity(y), atol=1e-6)   # float32 positions
    np.testing.assert_allclose(p.vel[:, 1], 0.01 * np.sin(4 * np.pi * p.pos[:, 0]), atol=1e-7)
    assert np.sum(p.mass) == pytest.approx(1.5, rel=0.01)
    dense, light = np.abs(y) < 0.15, np.abs(y) > 0.35
    assert abs(np.mean(p.rho[dense]) - 2.0) < 0.02 and abs(np.mean(p.rho[light]) - 1.0) < 0.01
    assert exact.mode_amplitude(p.pos, p.vel[:, 1], p.mass / p.rho) == pytest.approx(0.01, rel=0.02)
    loaded = params.load(files.par)
    assert loaded["iKernelType"] == 2 and loaded["nSmooth"] == 40 and loaded["bSphBalsara"] is True
    assert loaded["nSteps"] * loaded["dDelta"] == pytest.approx(2.0)


def test_colour_reads_the_fluid_from_the_mass(small):
    ic, files, scene, p = small
    c = mixing.colour(p.mass, scene)
    y = np.abs(p.pos[:, 1])
    assert np.all(c[y < 0.1] > 0.99) and np.all(c[y > 0.4] < 0.01)
    np.testing.assert_allclose(c, exact.density(p.pos[:, 1]) - 1.0, atol=1e-6)


def test_mixedness_is_zero_apart_and_one_when_shuffled(small):
    ic, files, scene, p = small
    V = p.mass / p.rho
    assert scene["mixing0"] == pytest.approx(mixing.mixedness(p.pos, p.mass, V, scene), rel=1e-5)
    assert 0.1 < scene["mixing0"] < 0.35          # the smooth interfaces and one kernel of smoothing
    shuffled = np.random.default_rng(1).permutation(np.where(np.abs(p.pos[:, 1]) < 0.25, 2.0, 1.0)) / 32 ** 2
    assert mixing.mixedness(p.pos, shuffled, V, scene) > 0.9       # 1 - 1/40 for a random colouring
    sharp = np.where(np.abs(p.pos[:, 1]) < 0.25, 2.0, 1.0) / 32 ** 2
    assert mixing.mixedness(p.pos, sharp, V, scene) < scene["mixing0"]


def test_metrics_of_a_halved_seed_and_past_linear_theory(small):
    ic, files, scene, p = small
    s = metrics.score(p, scene, 0.0)
    assert s.metrics["mode_amplitude_linear"] == pytest.approx(0.01)
    assert abs(s.metrics["amplitude_log_err"]) < 0.02
    assert abs(s.metrics["mixing_gain"]) < 1e-5 and abs(s.metrics["energy_err"]) < 1e-6
    p.vel[:, 1] *= 0.5
    half = metrics.score(p, scene, 0.0)
    assert half.metrics["amplitude_log_err"] == pytest.approx(s.metrics["amplitude_log_err"] + math.log(0.5), abs=1e-6)
    late = metrics.score(p, scene, 1.3)
    assert late.metrics["amplitude_log_err"] is None
    assert "nonlinear" in late.details["unmeasurable"]["amplitude_log_err"]
    assert late.details["resolution"]["interface"] == pytest.approx(0.025 / np.median(p.h), rel=1e-6)
    p.vel[:, 1] *= 2.0


def test_constant_viscosity_on_the_shear_stops_the_mode(small):
    """t = 0.6 on the 32^2 band: without Balsara's switch the shear's viscosity damps the mode.

    Measured: ln(M / M_linear) -0.80 with the switch, -2.56 without (at 64^2 and t = 1, the
    stability case's scene: -0.59 and -2.80); the threshold is the stability case's.
    """
    ic, files, scene, p = small
    err = {}
    for balsara in (False, True):
        cfg = EngineConfig(dim=2, box=(1.0, 1.0, 0.0), kernel=2, n_smooth=40.0, alpha=1.0, beta=2.0,
                           balsara=balsara, eta_courant=0.3, threads=1)
        run, rec, e0 = run_particles(p, scene, cfg, 60, 0.01)
        assert rec.total == pytest.approx(e0, rel=1e-3)
        err[balsara] = metrics.score(run, scene, 0.6).metrics["amplitude_log_err"]
    assert err[True] > -1.7 > err[False]


def test_kh_is_two_dimensional_only():
    with pytest.raises(UserError, match="kh: --dim 3; expected 2"):
        kh.kh_layout(3, 16)
