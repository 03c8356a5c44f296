"""Sod and Sedov ICs: the thesis's numbers from the layouts, and small generated ICs."""

import numpy as np
import pytest

from sphtest.io import params
from sphtest.errors import UserError
from sphtest.problems import common, presets
from sphtest.problems.sedov import ic as sedov
from sphtest.problems.sod import ic as sod
from sphtest.io.units import KBOLTZ, MHYDR, MSOLG, Units



def sig(x, digits=3):
    """x rounded to ``digits`` significant figures."""
    return float(f"{x:.{digits - 1}e}")


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("glasses")


def fast(dim):
    return {"steps": 3, "kernel": 0, "n_smooth": common.run_n_smooth(dim)}


# -- Sod: layout and states ----------------------------------------------------------

def test_sod_thesis_tube_counts_294912_and_mass_one_256th():
    layout = sod.sod_layout(3, 256)
    assert layout.left.shape == (256, 32, 32) and layout.right.shape == (128, 16, 16)
    assert (layout.n_left, layout.n_right, layout.n_total) == (262144, 32768, 294912)
    assert layout.box == (1.0, 1 / 16, 1 / 16)
    assert layout.left.box == layout.right.box == (1.0, 1 / 8, 1 / 8)
    assert layout.total_mass == pytest.approx(1 / 256, rel=1e-15)
    assert layout.particle_mass == pytest.approx(1 / 256 / 294912, rel=1e-15)
    assert layout.rho_left == pytest.approx(16 / 9, rel=1e-14)
    assert layout.rho_right == pytest.approx(2 / 9, rel=1e-14)


def test_sod_cube_is_halves_of_128_and_64_cubes():
    layout = sod.sod_layout(3, 64, "cube")
    assert layout.left.shape == (128,) * 3 and layout.right.shape == (64,) * 3
    assert layout.n_total == 128 ** 3 // 2 + 64 ** 3 // 2 == 1179648
    assert layout.rho_left == pytest.approx(16 / 9) and layout.rho_right == pytest.approx(2 / 9)


def test_sod_1d_resolution_is_dense_count_with_spacing_ratio_8():
    layout = sod.sod_layout(1, 640)
    assert (layout.n_left, layout.n_right) == (640, 80)
    ic = sod.make_sod(1, 640)
    x = ic.snapshot.gas["x"].astype(float)
    dx_left = np.diff(np.sort(x[x < 0]))
    dx_right = np.diff(np.sort(x[x >= 0]))
    assert np.allclose(dx_right.mean() / dx_left.mean(), 8.0, rtol=1e-5)


def test_sod_states_match_thesis_densities_and_pressures():
    states = sod.sod_states()
    left, right = states["left"], states["right"]
    # Thesis §3.4.1: 2.95e-19 and 3.69e-20 kg/m^3.
    assert sig(left["rho_kgm3"]) == 2.95e-19 and sig(right["rho_kgm3"]) == 3.69e-20
    # Thesis: P = k_B/m_H rho T with k_B = 1.38e-23, m_H = 1.66e-27 on its rounded densities.
    thesis_gas = 1.38e-23 / 1.66e-27
    assert sig(thesis_gas * 2.95e-19 * 10) == 2.45e-14
    assert sig(thesis_gas * 3.69e-20 * 8) == 2.45e-15
    # pkdgrav3's m_H is 1.67e-24 g: the code's pressures are 1.66/1.67 of the thesis formula
    # on the same density, 2.438e-14 and 2.438e-15 Pa.
    for s in (left, right):
        assert s["P_Pa"] / (thesis_gas * s["rho_kgm3"] * s["T_K"]) == pytest.approx(1.66 / 1.67, rel=1e-12)
    assert sig(left["P_Pa"], 4) == 2.438e-14 and sig(right["P_Pa"], 4) == 2.438e-15
    assert left["P"] / right["P"] == pytest.approx(10.0, rel=1e-14)
    assert left["rho"] / right["rho"] == pytest.approx(8.0, rel=1e-14)


def test_sod_thesis_end_time_lies_just_inside_valid_until():
    ic = sod.make_sod(1, 80)
    t_end = ic.parameters["nSteps"] * ic.parameters["dDelta"]
    assert t_end == pytest.approx(1.0)              # thesis: 100 steps of 0.01
    assert t_end <= ic.scene["valid_until"] < 1.1    # shocks from x = 0 and x = 1/2 meet at ~1.02
    assert ic.scene["interfaces"] == [0.0, 0.5]
    assert ic.scene["window"] == [-0.25, 0.25]


def test_sod_end_after_valid_until_is_refused():
    with pytest.raises(UserError, match="valid_until"):
        sod.make_sod(1, 80, n_steps=200, dDelta=0.01)


def test_sod_placement_is_sod_combine():
    layout = sod.sod_layout(3, 256)
    corners = np.array([[-0.5, -1 / 16, -1 / 16], [0.5 - 1e-9, 1 / 16 - 1e-9, 0.0]])
    left, right = sod.place(layout, corners, corners)
    assert left[0] == pytest.approx([-0.5, -1 / 32, -1 / 32])
    assert left[1] == pytest.approx([0.0, 1 / 32, 0.0], abs=1e-8) and left[1, 0] < 0
    assert right[0] == pytest.approx([0.0, -1 / 32, -1 / 32])
    assert right[1] == pytest.approx([0.5, 1 / 32, 0.0], abs=1e-8) and right[1, 0] < 0.5


# -- Sod: generated ICs ---------------------------------------------------------------------

def test_sod_ci_1d_mass_centre_momentum_and_temperatures():
    ic = sod.make_sod(1, 200)
    gas = ic.snapshot.gas
    assert len(gas) == 225 == ic.scene["n_particles"]
    x = gas["x"].astype(float)
    m = gas["mass"].astype(float)
    assert m.sum() == pytest.approx(1.0, rel=1e-6)                 # mean density 1 in a unit tube
    # Centre of mass: 8/9 of the mass around x = -1/4, 1/9 around +1/4.
    assert np.sum(m * x) / m.sum() == pytest.approx(-7 / 36, rel=1e-5)
    assert np.abs(gas["vx"]).max() == 0 and np.abs(gas["vy"]).max() == 0
    assert np.all(gas["temp"][x < 0] == 10.0) and np.all(gas["temp"][x >= 0] == 8.0)
    # SPH density away from the interfaces: the state's, up to the cubic spline's
    # 0.3% lattice-sum bias at nSmooth 5, and the same for every particle.
    inner_left = np.abs(x + 0.25) < 0.1
    inner_right = np.abs(x - 0.25) < 0.05
    assert gas["rho"][inner_left] == pytest.approx(16 / 9, rel=5e-3)
    assert gas["rho"][inner_right] == pytest.approx(2 / 9, rel=5e-3)
    assert np.ptp(gas["rho"][inner_left]) < 1e-6
    # hsmooth = fBall/2 with 2 fBall rho / m = nSmooth (5 in 1D).
    fball = 2 * gas["hsmooth"][inner_left].astype(float)
    assert 2 * fball * gas["rho"][inner_left] / m[inner_left] == pytest.approx(5.0, rel=1e-3)


def test_sod_2d_strip_places_glasses_in_their_halves(cache):
    layout = sod.sod_layout(2, 32)
    assert layout.left.shape == (32, 32) and layout.right.shape == (8, 16)
    ic = sod.make_sod(2, 32, cache=cache, glass_options=fast(2))
    gas = ic.snapshot.gas
    x, y = gas["x"].astype(float), gas["y"].astype(float)
    assert len(gas) == 1024 + 128
    assert np.count_nonzero(x < 0) == 1024 and x.min() >= -0.5 and x.max() < 0.5
    assert np.abs(y).max() <= 0.25 and np.all(gas["z"] == 0)
    assert gas["mass"].astype(float).sum() == pytest.approx(1.0 * 0.5, rel=1e-6)
    # Isentrope: T / rho_glass^(gamma-1) is one constant per side, and T ~ T_side.
    assert np.mean(gas["temp"][x < 0]) == pytest.approx(10.0, rel=0.02)
    assert np.mean(gas["temp"][x >= 0]) == pytest.approx(8.0, rel=0.02)
    assert ic.scene["glass"]["left"]["start"] == "perturbed"          # square cells
    assert ic.scene["glass"]["right"]["start"] == "random"            # 8:1 in 2D has no square lattice


def test_sod_3d_small_tube_box_and_state_counts(cache):
    ic = sod.make_sod(3, 32, cross=16, cache=cache, glass_options=fast(3))
    gas = ic.snapshot.gas
    x, y, z = (gas[c].astype(float) for c in "xyz")
    assert ic.scene["left"]["n"] == 32 * 16 * 16 and ic.scene["right"]["n"] == 16 * 8 * 8
    assert ic.scene["box"] == [1.0, 0.25, 0.25]
    assert np.abs(y).max() <= 0.125 and np.abs(z).max() <= 0.125
    assert np.count_nonzero(x < 0) == ic.scene["left"]["n"]
    assert np.sum(gas["mass"].astype(float)) == pytest.approx(1 / 16, rel=1e-6)
    par = params.loads(params.dumps({**ic.parameters, "achInFile": "a.tipsy"}), dialect="2023")
    assert not par.is_sphtest_only()
    assert params.box_lengths(par) == (1.0, 0.25, 0.25)


def test_sod_wrong_glass_is_refused():
    layout = sod.sod_layout(1, 16)
    good = common.lattice_block((2,), (1.0,))
    with pytest.raises(UserError, match="15 particles; expected 16"):
        sod.sod_from_blocks(layout, common.lattice_block((15,), (1.0,)), good)
    with pytest.raises(UserError, match=r"expected \(16, 1\)"):
        sod.sod_from_blocks(layout, common.lattice_block((4, 4), (1.0, 1.0)), good)
    with pytest.raises(UserError, match="box"):
        sod.sod_from_blocks(layout, common.lattice_block((16,), (2.0,)), good)


def test_sod_resolution_that_breaks_the_ratio_is_refused():
    with pytest.raises(UserError, match="multiple of 8"):
        sod.sod_layout(1, 100)
    with pytest.raises(UserError, match="--dim 3"):
        sod.sod_layout(2, 64, "cube")
    with pytest.raises(UserError, match="even number >= 16"):
        sod.sod_layout(3, 8, "cube")


# -- Sedov ---------------------------------------------------------------------------------

def test_sedov_single_particle_temperature_thesis_2_17e9():
    units = Units(*sedov.UNITS)
    m = 1 / 128 ** 3
    T = sedov.injection_temperature(sedov.ENERGY_J, m, 1, units)
    # The same with pkdgrav3's constants in cgs: T = 2 m_H E / (3 k_B m).
    m_g = m * 2.65e9 * MSOLG
    assert T == pytest.approx(2 * MHYDR * 6.78e53 / (3 * KBOLTZ * m_g), rel=1e-12)
    # The thesis's eq. 3.21: k_B 1.38e-23, m_H 1.66e-27, m_b 2.51e33 kg -> 2.17e9 K.
    thesis = 2 * 1.66e-27 * 6.78e46 / (3 * 2.51e33 * 1.38e-23)
    assert sig(thesis) == 2.17e9
    # They differ by pkdgrav3's m_H (1.67e-24 g) and its unrounded particle mass.
    m_kg = m * units.mass_kg
    assert sig(m_kg) == 2.51e33
    assert T / thesis == pytest.approx((1.67 / 1.66) * (2.51e33 / m_kg), rel=1e-12)
    assert abs(T / 2.17e9 - 1) < 0.006


def test_sedov_ball_of_71_temperature_thesis_3_06e7():
    T71 = sedov.injection_temperature(sedov.ENERGY_J, 1 / 128 ** 3, 71)
    assert sig(T71) == 3.06e7
    # The thesis's 3.06e7 is its rounded 2.17e9 over 71; its own constants give 3.05e7.
    assert sig(2.17e9 / 71) == 3.06e7
    assert sig(2 * 1.66e-27 * 6.78e46 / (3 * 71 * 2.51e33 * 1.38e-23)) == 3.05e7


def test_sedov_thesis_ball_rule_picks_71_on_a_128_cube():
    # The central part of a 128^3 cell-centred lattice (the ball is far from its edges).
    axis = (np.arange(56, 72) + 0.5) / 128 - 0.5
    pos = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), -1).reshape(-1, 3)
    chosen, radius, rule = sedov.choose_injection(pos, "ball")
    assert len(chosen) == 71 and radius <= 0.05 and "71" in rule
    r = np.linalg.norm(pos, axis=1)
    assert radius == pytest.approx(np.sort(r)[70])
    assert np.count_nonzero(r < 0.02) == len(sedov.choose_injection(pos, "ball", radius=0.02)[0])
    one, r1, _ = sedov.choose_injection(pos, "particle")
    assert len(one) == 1 and r1 == pytest.approx(r.min())


def test_sedov_energy_nonpositive_is_refused_before_relaxing():
    for bad in (0.0, -6.78e46, float("nan"), float("inf")):
        with pytest.raises(UserError, match="expected a positive"):
            sedov.make_sedov(3, 128, energy_J=bad)


def test_sedov_radius_holding_no_particle_is_refused():
    pos = common.lattice((8, 8), (1.0, 1.0))
    with pytest.raises(UserError, match="holds no particle"):
        sedov.choose_injection(pos, "ball", radius=0.01)
    with pytest.raises(UserError, match="one of them"):
        sedov.choose_injection(pos, "ball", radius=0.1, count=3)


def test_sedov_3d_small_energy_mass_momentum(cache):
    ic = sedov.make_sedov(3, 16, cache=cache, glass_options=fast(3))
    gas = ic.snapshot.gas
    units = Units(*sedov.UNITS)
    m = gas["mass"].astype(float)
    assert len(gas) == 4096 and m.sum() == pytest.approx(1.0, rel=1e-6)
    assert np.all(gas["vx"] == 0)
    hot = gas["temp"] > 1e3
    assert np.count_nonzero(hot) == ic.scene["n_injected"]
    # 71 particles would reach r ~ 0.16 in a 16^3 glass: the rule takes r < 0.05.
    pos = np.column_stack([gas[c].astype(float) for c in "xyz"])
    r = np.linalg.norm(pos, axis=1)
    assert ic.scene["radius"] == 0.05 and np.count_nonzero(r < 0.05) == ic.scene["n_injected"]
    u = units.u_from_T(gas["temp"].astype(float), 5 / 3)
    assert np.sum(m[hot] * u[hot]) == pytest.approx(ic.scene["energy"], rel=1e-6)
    assert ic.scene["energy"] * units.energy_J == pytest.approx(6.78e46, rel=1e-12)
    assert np.mean(gas["temp"][~hot]) == pytest.approx(10.0, rel=0.02)


def test_sedov_1d_particle_sits_on_the_centre():
    ic = sedov.make_sedov(1, 200, inject="particle")
    gas = ic.snapshot.gas
    hot = np.flatnonzero(gas["temp"] > 1e3)
    assert len(hot) == 1 and gas["x"][hot[0]] == 0.0
    ball = sedov.make_sedov(1, 200)
    x = ball.snapshot.gas["x"].astype(float)
    hot = ball.snapshot.gas["temp"] > 1e3
    assert np.count_nonzero(hot) == 19 and np.sum(x[hot]) == pytest.approx(0.0, abs=1e-9)   # |x| < 0.05
    assert ball.parameters["iSphDimension"] == 1


def test_sedov_parameters_are_the_thesis_run():
    ic = sedov.make_sedov(1, 100)
    values = {**ic.parameters, "achInFile": "b.tipsy", "achOutName": "b"}
    par = params.loads(params.dumps(values), dialect="2023")
    assert par["nSteps"] == 300 and par["dDelta"] == 0.0005 and par["iOutInterval"] == 50
    assert par["dEtaCourant"] == 0.3 and par["dConstAlpha"] == 1.5 and par["dConstBeta"] == 3.0
    assert par["dKpcUnit"] == 6.0 and par["dMsolUnit"] == 2.65e9
    assert par["bGasConsistentPrediction"] and not par["bGasOnTheFlyPrediction"]
    assert par.is_sphtest_only()       # 1D needs iSphDimension


# -- presets -----------------------------------------------------------------------------

def test_preset_ladders_and_overrides():
    ladder = presets.resolve("sod", "ladder-1d")
    assert [b.resolution for b in ladder] == [80, 160, 320, 640, 1280]
    assert [b.suffix for b in ladder][0] == "-r80"
    one = presets.resolve("sod", "ladder-1d", resolution=640)
    assert len(one) == 1 and one[0].layout().n_right == 80
    thesis = presets.resolve("sedov", "thesis", inject="particle")[0]
    assert thesis.options.get("radius") is None and thesis.layout().n == 128 ** 3
    assert presets.resolve("sedov", "thesis")[0].options["radius"] == 0.02
    with pytest.raises(UserError, match="for sedov"):
        presets.resolve("sod", "ci", inject="ball")
    with pytest.raises(UserError, match="ladder-3d"):
        presets.resolve("sod", "nope")


@pytest.mark.slow
def test_sod_cube_ci_halves_are_exact(cache):
    ic = sod.make_sod(3, 16, "cube", cache=cache, glass_options=fast(3))
    x = ic.snapshot.gas["x"].astype(float)
    assert len(x) == 32 ** 3 // 2 + 16 ** 3 // 2 and np.count_nonzero(x < 0) == 32 ** 3 // 2
    assert ic.scene["box"] == [1.0, 1.0, 1.0] and ic.scene["geometry"] == "cube"
    assert np.median(ic.snapshot.gas["rho"][np.abs(x + 0.25) < 0.1]) == pytest.approx(16 / 9, rel=0.03)
    assert np.median(ic.snapshot.gas["rho"][np.abs(x - 0.25) < 0.1]) == pytest.approx(2 / 9, rel=0.03)


@pytest.mark.slow
def test_sod_thesis_ic_from_scratch(tmp_path):
    ic = sod.make_sod(3, 256, cache=tmp_path, preset="thesis")
    gas = ic.snapshot.gas
    x = gas["x"].astype(float)
    assert len(gas) == 294912 and np.count_nonzero(x < 0) == 262144
    assert gas["mass"].astype(float).sum() == pytest.approx(1 / 256, rel=1e-5)
    inner = np.abs(x + 0.25) < 0.1
    assert np.median(gas["rho"][inner]) == pytest.approx(16 / 9, rel=0.01)
