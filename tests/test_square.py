"""The square test: its IC's densities and pressure, its shape metrics on exact squares and circles,
the exact solution carried by the velocity, ``sphtest analytic square`` and the stability case."""
from __future__ import annotations

import io
import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from sphtest.commands.analytic import command as analytic
from sphtest.errors import UserError
from sphtest.problems import common
from sphtest.problems.square import ic as square, metrics
from sphtest.scoring.snapshot import particles
from sphtest.workflows import stability

FAST = {"steps": 3, "kernel": 0, "n_smooth": 20.0}


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    cache = tmp_path_factory.mktemp("glasses")
    return (square.make_square(2, 32, cache=cache, glass_options=FAST),
            square.make_square(2, 32, cache=cache, glass_options=FAST, moving=True))


def test_layout_refuses_3d_and_odd_resolutions():
    with pytest.raises(UserError, match="two-dimensional"):
        square.square_layout(3, 32)
    with pytest.raises(UserError, match="multiple of 4"):
        square.square_layout(2, 30)


def test_ic_contrast_by_spacing_at_equal_mass(built):
    ic, _ = built
    gas = ic.snapshot.gas
    pos = ic.snapshot.gas_pos()[:, :2]
    assert ic.scene["n_square"] == 32 * 32
    assert abs(ic.scene["n_gas"] - 0.75 * 32 * 32) < 0.03 * 768      # the cut glass varies by a few
    assert np.all(gas["mass"] == np.float32(1.0 / 32 ** 2))
    sd = metrics.signed_distance(pos, square.HALF_SIDE)
    support = 2.0 * np.asarray(gas["hsmooth"], dtype=float)
    rho = np.asarray(gas["rho"], dtype=float)
    deep_in, far_out = sd < -support, sd > support
    assert np.count_nonzero(deep_in) > 200 and np.count_nonzero(far_out) > 200
    assert abs(np.median(rho[deep_in]) / 4.0 - 1.0) < 0.03
    assert abs(np.median(rho[far_out]) - 1.0) < 0.03
    # Nominal u of each region: P = (gamma - 1) rho_nominal u = 2.5 to float32 temperatures.
    p = particles(ic.snapshot, ic.scene)
    nominal = np.where(sd < 0, 4.0, 1.0)
    assert np.allclose((5 / 3 - 1.0) * nominal * p.u, 2.5, rtol=1e-6)


def test_moving_ic_velocity_and_centre_home_after_one(built):
    _, moving = built
    vel = moving.snapshot.gas_vel()
    assert np.allclose(vel[:, :2], 1.0) and np.all(vel[:, 2] == 0)
    assert np.allclose(square.exact_centre(moving.scene, 1.0), 0.0, atol=1e-12)
    assert np.allclose(square.exact_centre(moving.scene, 0.75), [-0.25, -0.25])


def _with_density(ic, inside):
    p = particles(ic.snapshot, ic.scene)
    p.rho = np.where(inside, 4.0, 1.0)
    p.P = np.full(p.n, 2.5)
    return p


def test_shape_metrics_of_the_exact_square_are_near_zero(built):
    ic, _ = built
    pos = ic.snapshot.gas_pos()
    score = metrics.score_square(_with_density(ic, square.inside_square(pos)), ic.scene, 0.0)
    m = {**score.metrics, **score.details["shape_measured"]}
    assert score.metrics["corner_rounding"] is None       # 13 h: not judged
    # The nearest-particle boundary lies within half a gas spacing (1/64 = 0.0625 a) of the true one.
    assert m["boundary_dev"] < 0.05 and abs(m["edge_err"]) < 0.03 and abs(m["corner_rounding"]) < 0.15
    assert m["pressure_blip"] == 0.0 and m["v_rms"] == 0.0
    assert score.details["resolution"]["side"] > 10


def test_equal_area_circle_reads_as_fully_rounded(built):
    ic, _ = built
    pos = ic.snapshot.gas_pos()
    radius = math.sqrt(0.25 / math.pi)        # the square's area
    m = metrics.score_square(_with_density(ic, np.hypot(pos[:, 0], pos[:, 1]) < radius), ic.scene,
                             0.0).details["shape_measured"]
    theta = np.linspace(0.0, 2.0 * math.pi, 3601)
    dev = (radius - metrics.square_radius(theta, 0.25)) / 0.25
    assert abs(m["boundary_dev"] - math.sqrt(np.mean(dev ** 2))) < 0.015
    assert abs(m["edge_err"] - (radius / 0.25 - 1.0)) < 0.03
    assert abs(m["corner_rounding"] - 1.0) < 0.15


def test_metrics_follow_the_moving_square_and_see_a_contact_blip(built):
    ic, moving = built
    pos = ic.snapshot.gas_pos()
    at_rest = metrics.score_square(_with_density(ic, square.inside_square(pos)), ic.scene, 0.0).details["shape_measured"]
    p = _with_density(moving, square.inside_square(pos))
    p.pos[:, :2] = np.mod(p.pos[:, :2] + 0.3 + 0.5, 1.0) - 0.5       # carried by v t, t = 0.3
    sd = metrics.signed_distance(pos[:, :2], 0.25)
    p.P = np.where(np.abs(sd) < 0.01, 3.0, 2.5)                       # a 20 % blip on the contact
    score = metrics.score_square(p, moving.scene, 0.3)
    m = score.metrics
    for name in metrics.SHAPE_METRICS:
        assert abs(score.details["shape_measured"][name] - at_rest[name]) < 0.01, name
    assert m["pressure_blip"] == pytest.approx(0.2) and m["pressure_noise"] == 0.0


def _csv(text):
    data = np.loadtxt(io.StringIO(text), delimiter=",", skiprows=1)
    return text.splitlines()[0].split(","), data


def test_analytic_square_standard_and_moving_sidecar(tmp_path, built):
    result = CliRunner().invoke(analytic, ["square", "-t", "0.3", "-n", "11"])
    assert result.exit_code == 0, result.output
    header, data = _csv(result.output)
    assert header == ["x", "rho", "v", "P", "u"]
    assert list(data[:, 1]) == [1, 1, 1, 4, 4, 4, 4, 4, 1, 1, 1]
    assert np.allclose(data[:, 3], 2.5) and np.allclose(data[:, 1] * data[:, 4] * (2 / 3), 2.5)
    _, moving = built
    side = tmp_path / "moving.json"
    side.write_text(json.dumps(moving.scene))
    result = CliRunner().invoke(analytic, ["square", "-t", "0.5", "-n", "11", "--ic", str(side)])
    header, data = _csv(result.output)
    # Half a box on at v = (1, 1): the square straddles the box's corners, the cut at y = -1/2.
    assert list(data[:, 1]) == [4, 4, 4, 1, 1, 1, 1, 1, 4, 4, 4] and np.all(data[:, 2] == 1.0)


def test_analytic_square_refuses_3d():
    result = CliRunner().invoke(analytic, ["square", "-t", "1", "--dim", "3"])
    assert isinstance(result.exception, UserError) and "two-dimensional" in str(result.exception)


@pytest.mark.slow
def test_density_entropy_square_bulges_conductivity_keeps_its_edges(tmp_path):
    ctx = stability.Context(tmp_path, cache=tmp_path / "glasses", threads=2, quiet=True)
    rec = {r["variant"]: r for r in stability.run_case(stability.get_case("square"), ctx)}
    bare, fixed = rec["density-entropy"], rec["conductivity"]
    assert bare["ok"] and fixed["ok"], (bare, fixed)
    assert bare["value"] > 1.5 * bare["threshold"] and bare["threshold"] > 4 * abs(fixed["value"])
    assert bare["also"]["pressure_blip"] > 4 * fixed["also"]["pressure_blip"]
    assert bare["also"]["corner_rounding"] > fixed["also"]["corner_rounding"]


def test_square_ic_refuses_a_glass_of_the_wrong_box(built):
    layout = square.square_layout(2, 32)
    wrong = common.lattice_block((32, 32), (1.0, 1.0))
    with pytest.raises(UserError, match="square glass"):
        square.square_from_blocks(layout, wrong, wrong)


def test_figure_draws_the_density_map_and_outline(tmp_path, built):
    from sphtest.problems.square.figures import square_figure
    ic, _ = built
    score = metrics.score_square(particles(ic.snapshot, ic.scene), ic.scene, 0.0)
    square_figure(score, tmp_path / "square.png", {"snapshot": "ic"}, "PASS")
    assert (tmp_path / "square.png").stat().st_size > 20000
