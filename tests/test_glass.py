"""Glasses: start sets, quality figures, isentropes, relaxation, tiling, files."""
import math

import numpy as np
import pytest

from sphtest.glass import make as G
from sphtest.glass import quality as gq
from sphtest.io import tipsy
from sphtest.errors import UserError
from sphtest.io.units import Units

THESIS_BOX = (1.0, 0.125, 0.125)


def lattice(shape, box):
    pos, _ = G.start_positions("perturbed", shape, box, len(shape), perturbation=(0.5, 0.5))
    return pos


# -- quality figures on known distributions ---------------------------------------------

def test_perfect_lattice_has_no_density_noise_and_full_grid_survival():
    pos = lattice((16, 16, 16), (1.0, 1.0, 1.0))
    q = gq.quality(pos, (1.0, 1.0, 1.0), 3)
    assert q["density_noise"] < 1e-6
    assert q["grid_survival"] == pytest.approx(1.0, abs=1e-9)
    assert q["s_lattice_max"] == pytest.approx(4096, rel=1e-9)


def test_random_set_is_noisy_and_its_structure_factor_is_about_one():
    pos, _ = G.start_positions("random", (16, 16, 16), (1.0, 1.0, 1.0), 3, seed=5)
    q = gq.quality(pos, (1.0, 1.0, 1.0), 3, grid_shape=(16, 16, 16))
    assert q["density_noise"] > 0.3                 # the thesis's fig. 3.1 scatter
    assert 0.5 < q["s_lattice_mean"] < 2.0          # <S> = 1 for independent points
    assert q["grid_survival"] < 2e-3


def test_perturbed_grid_keeps_the_predicted_lattice_peak():
    # Offsets U(0.1, 0.9) per axis: S/N = |<exp(2 pi i U)>|^2 = (sin(0.2 pi) / (0.8 pi))^2 along an axis.
    pos, _ = G.start_positions("perturbed", (32, 32, 32), (1.0, 1.0, 1.0), 3, seed=1)
    q = gq.quality(pos, (1.0, 1.0, 1.0), 3)
    expected = (math.sin(0.2 * math.pi) / (0.8 * math.pi)) ** 2
    assert q["grid_survival"] == pytest.approx(expected, rel=0.1)


def test_thesis_files_measure_as_the_thesis_reports(thesis_dir):
    snap = tipsy.read(thesis_dir / "sod_ic_grid_isentrope_right_relaxed1600.tipsy")
    q = gq.quality(snap.gas_pos(), THESIS_BOX, 3, temperature=snap.gas["temp"], vel=snap.gas_vel())
    assert q["grid_shape"] == [128, 16, 16]
    assert q["density_noise"] == pytest.approx(0.0079, abs=2e-4)
    assert q["pressure_noise"] == pytest.approx(0.0188, abs=5e-4)
    assert q["vrms"] == pytest.approx(5.0e-5, rel=0.01)


# -- start distributions ------------------------------------------------------------------

def test_perturbed_grid_is_the_thesis_generator_and_reproducible():
    shape, box = (8, 4, 2), (1.0, 0.5, 0.25)
    a, _ = G.start_positions("perturbed", shape, box, 3, seed=7)
    b, _ = G.start_positions("perturbed", shape, box, 3, seed=7)
    c, _ = G.start_positions("perturbed", shape, box, 3, seed=8)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    dx = 1.0 / 8
    # particle i = x + Nx*(y + Ny*z) sits at ((ix - Nx/2 + U) dx, ...), U in [0.1, 0.9]
    i = np.arange(64)
    idx = np.stack([i % 8, (i // 8) % 4, i // 32], axis=1)
    frac = a / dx - (idx - np.array(shape) / 2)
    assert frac.min() >= 0.1 - 1e-12 and frac.max() <= 0.9 + 1e-12


def test_grid_velocities_start_has_the_requested_rms_speed_and_no_momentum():
    pos, vel = G.start_positions("grid-velocities", (8, 8), (1.0, 1.0), 2, seed=3, velocity=0.02)
    assert np.sqrt(np.mean(np.sum(vel ** 2, axis=1))) == pytest.approx(0.02, rel=1e-12)
    assert np.abs(vel.sum(axis=0)).max() < 1e-14
    assert gq.quality(pos, (1.0, 1.0), 2)["density_noise"] < 1e-6


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_start_sets_fill_the_box_in_every_dimension(dim):
    shape = (40, 20, 10)[:dim]
    box = (1.0, 0.5, 0.25)[:dim]
    for kind in ("perturbed", "random"):
        pos, _ = G.start_positions(kind, shape, box, dim, seed=2)
        assert pos.shape == (math.prod(shape), dim)
        assert np.all(pos >= -np.array(box) / 2) and np.all(pos < np.array(box) / 2)


# -- bad options ----------------------------------------------------------------------------

def test_zero_particles_refused():
    with pytest.raises(UserError, match="zero particles"):
        G.start_positions("perturbed", (16, 0, 16), (1, 1, 1), 3)


def test_non_cubic_cells_refused_naming_the_axis():
    with pytest.raises(UserError, match=r"cell size along z .*expected cubic cells") as err:
        G.start_positions("perturbed", (128, 16, 16), (1.0, 0.125, 0.25), 3)
    assert "\n" not in str(err.value)


def test_negative_damping_refused():
    pos = lattice((8, 8), (1.0, 1.0))
    with pytest.raises(UserError, match="--damper: -0.1; expected a damping >= 0"):
        G.relax(pos, (1.0, 1.0), 2, steps=1, dDelta=0.1, damper=-0.1)


def test_unknown_stop_target_refused():
    with pytest.raises(UserError, match="--stop-at: 'rho' is unknown"):
        G._parse_stop("rho=0.1")


# -- isentropes and relaxation --------------------------------------------------------------

def test_isentrope_placement_puts_every_particle_on_one_entropy():
    pos, _ = G.start_positions("random", (8, 8, 8), (1.0, 1.0, 1.0), 3, seed=4)
    _, _, eng = G.relax(pos, (1.0, 1.0, 1.0), 3, steps=0, dDelta=0.1, damper=0.0, kernel=0, gamma=1.4, u0=2.0)
    rho = eng.get("rho")
    assert rho.std() / rho.mean() > 0.3           # very different densities...
    entropy = eng.get("pressure") / rho ** 1.4
    assert entropy.std() / entropy.mean() < 1e-12  # ...one isentrope
    # and T_i = T* (rho*/rho_i)^(1-gamma) with T* at the mean density
    u = eng.get("u")
    assert np.allclose(u, 2.0 * (rho / rho.mean()) ** 0.4, rtol=1e-12)


def test_short_relaxation_lowers_noise_and_keeps_particles_mass_and_box():
    box = (1.0, 1.0)
    pos0, _ = G.start_positions("perturbed", (32, 32), box, 2, seed=1)
    u0 = float(Units(*G.THESIS_UNITS).u_from_T(10.0, 1.4))
    dt = G.recommended_dDelta((32, 32), box, 2, u0, 1.4)
    pos, history, eng = G.relax(pos0, box, 2, steps=20, dDelta=dt, damper=0.05, kernel=0, gamma=1.4, u0=u0,
                                isentrope_every=5)
    before = gq.quality(pos0, box, 2)["density_noise"]
    after = gq.quality(pos, box, 2)["density_noise"]
    assert after < before / 3
    assert eng.n == 1024 and pos.shape == (1024, 2)
    assert eng.get("mass").sum() == pytest.approx(1.0, rel=1e-12)
    assert np.all(np.abs(pos) <= 0.5)
    assert len(history) == 21 and history[-1]["step"] == 20


def test_stop_at_noise_ends_the_run_once_the_target_is_met():
    box = (1.0, 1.0)
    pos0, _ = G.start_positions("perturbed", (32, 32), box, 2, seed=1)
    u0 = float(Units(*G.THESIS_UNITS).u_from_T(10.0, 1.4))
    dt = G.recommended_dDelta((32, 32), box, 2, u0, 1.4)
    _, history, _ = G.relax(pos0, box, 2, steps=200, dDelta=dt, damper=0.05, kernel=0, gamma=1.4, u0=u0,
                            stop_at="noise=0.03")
    assert len(history) - 1 < 200
    assert history[-1]["measured_noise"] <= 0.03 < history[-2]["measured_noise"]


# -- glasses: tiling, scaling, cache, files ----------------------------------------------------

@pytest.fixture(scope="module")
def small_glass(tmp_path_factory):
    return G.cached_glass(cache_dir=tmp_path_factory.mktemp("cache"), shape=(24, 24), box=(1.0, 1.0),
                          steps=40, gamma=1.4)


def test_tiled_glass_has_no_seams(small_glass):
    tiled = G.tile(small_glass, (2, 3))
    assert tiled.n == 6 * small_glass.n and tiled.box == (2.0, 3.0)
    tile_noise = gq.quality(small_glass.pos, small_glass.box, 2)["density_noise"]
    tiled_noise = gq.quality(tiled.pos, tiled.box, 2)["density_noise"]
    assert tiled_noise == pytest.approx(tile_noise, rel=0.03)
    # A seam (a gap of a tenth of a spacing between copies) would show at once.
    gap = G.tile(G.Glass(pos=small_glass.pos * 0.99, box=small_glass.box, dim=2), (2, 3))
    assert gq.quality(gap.pos, gap.box, 2)["density_noise"] > 2 * tile_noise


@pytest.fixture(scope="module")
def small_glass_3d(tmp_path_factory):
    return G.cached_glass(cache_dir=tmp_path_factory.mktemp("cache3d"), shape=(8, 8, 8), box=(1.0, 1.0, 1.0),
                          kernel=1, n_smooth=50.0, steps=60, gamma=5 / 3)


def test_tiled_3d_glass_is_as_smooth_at_its_seams_as_inside(small_glass_3d):
    # The thesis-sized ICs tile a 16^3 glass hundreds of times: a periodic glass must
    # meet its copies as it meets itself, so the particles within a spacing of a face
    # between copies scatter as the others do.
    base = small_glass_3d
    tiled = G.tile(base, (2, 2, 2))
    rho = gq.measure_density(tiled.pos, tiled.box, 3)
    seam, interior = gq.seam_noise(tiled.pos, rho, tiled.box, (2, 2, 2), width=base.spacing)
    assert seam < 1.25 * interior
    assert gq.noise(rho) == pytest.approx(base.quality["density_noise"], rel=0.01)
    # A copy mirrored along x is still a periodic glass but meets its neighbours at
    # faces that do not fit: that shows at the seams.
    right = tiled.pos[:, 0] >= 0
    mirrored = tiled.pos.copy()
    mirrored[right, 0] = base.box[0] - mirrored[right, 0]
    mirrored = G.wrap(mirrored, tiled.box)
    rho_m = gq.measure_density(mirrored, tiled.box, 3)
    seam_m, interior_m = gq.seam_noise(mirrored, rho_m, tiled.box, (2, 1, 1), width=base.spacing)
    assert seam_m > 2 * interior_m


def test_scale_is_uniform_only(small_glass):
    scaled = G.scale(small_glass, (0.5, 0.5))
    assert np.allclose(scaled.pos, small_glass.pos * 0.5)
    assert scaled.mass_for_density(2.0) == pytest.approx(2.0 * 0.25 / small_glass.n)
    with pytest.raises(UserError, match="axis y would stretch by 2"):
        G.scale(small_glass, (1.0, 2.0))


def test_cached_glass_second_call_reads_the_same_glass(tmp_path, monkeypatch):
    recipe = dict(shape=(12, 12), box=(1.0, 1.0), steps=10, gamma=1.4)
    first = G.cached_glass(cache_dir=tmp_path, **recipe)

    def no_relaxing(**kwargs):
        raise AssertionError("relaxed again instead of reading the cache")

    monkeypatch.setattr(G, "make_glass", no_relaxing)
    second = G.cached_glass(cache_dir=tmp_path, **recipe)
    assert np.array_equal(first.pos, second.pos) and second.quality == first.quality
    assert len(list((tmp_path / "glasses").glob("glass-*.npz"))) == 1


def test_write_and_read_glass_round_trip_with_sidecar(tmp_path, small_glass):
    out = tmp_path / "g.tipsy"
    units = Units(*G.THESIS_UNITS)
    G.write_glass(out, small_glass, 10.0, units, 1.4, density=2.0)
    snap = tipsy.read(out)
    assert snap.gas["mass"].sum() == pytest.approx(2.0, rel=1e-6)
    assert np.mean(snap.gas["temp"]) == pytest.approx(10.0, rel=0.01)
    back, source = G.read_glass(out)
    assert source.startswith("sidecar") and back.box == (1.0, 1.0) and back.dim == 2
    assert np.allclose(back.pos, small_glass.pos, atol=1e-6)
    assert back.quality["density_noise"] == small_glass.quality["density_noise"]


def test_box_inferred_from_the_extent_as_pkdgrav3_users_lay_it_out(thesis_dir):
    rng = np.random.default_rng(0)
    pos = rng.uniform([-0.495, -0.062, -0.062], [0.495, 0.062, 0.062], size=(2000, 3))
    assert G.infer_box(pos, 3) == (1.0, 0.125, 0.125)          # extent 0.99 x 0.124 -> 1 x 1/8
    glass, source = G.read_glass(thesis_dir / "sod_ic_grid_isentrope_right.tipsy")
    assert source == "particle extent" and glass.box == THESIS_BOX
    with pytest.raises(UserError, match="disagrees with the box 1,0.125,0.125"):
        G.read_glass(thesis_dir / "sod_ic_grid_isentrope_right.tipsy", box=(1.0, 0.25, 0.25))


def test_two_glasses_relaxed_at_once_are_the_ones_relaxed_in_turn(tmp_path, monkeypatch):
    """A tube's two one-thread glasses relax side by side (a core each), to the same bits."""
    from concurrent import futures

    from sphtest.problems import common

    specs = [{"shape": (16, 16), "box": (1.0, 1.0), "seed": 0}, {"shape": (16, 8), "box": (1.0, 0.5), "seed": 1}]
    options = {"steps": 12}
    pools = []
    real_pool = futures.ThreadPoolExecutor

    def counting_pool(*args, **kwargs):
        pools.append(kwargs.get("max_workers"))
        return real_pool(*args, **kwargs)

    monkeypatch.setattr(futures, "ThreadPoolExecutor", counting_pool)
    monkeypatch.setattr("sphtest.engine.threads.available_cores", lambda: 2)
    together = common.glass_blocks(specs, cache=tmp_path / "a", glass_options=options)
    assert pools == [2]
    in_turn = common.glass_blocks(specs, cache=tmp_path / "b", glass_options=dict(options, threads=1))
    assert pools == [2]  # an explicit thread count: one after the other
    for a, b in zip(together, in_turn):
        assert a.pos.shape == b.pos.shape and np.array_equal(a.pos, b.pos)
    assert together[0].pos.shape == (256, 2) and together[1].pos.shape == (128, 2)
