"""What the figures draw: the reference the metrics use, a panel with data, own y axes, units, no
machine paths; and the suite's page fits its width with figures at their own size."""
import json

import numpy as np
import pytest

from sphtest import cli
from sphtest.glass import plots as glass_plots
from sphtest.io import scene as scenes
from sphtest.problems.sedov import figures as sedov_figures
from sphtest.problems.sod import figures as sod_figures
from sphtest.problems.sod.analytic import sod_profile
from sphtest.scoring import plots, score
from sphtest.workflows import suite_report

from synthetic_snapshots import sedov_scene, sedov_snapshot, sod_scene, sod_snapshot

_SEEN = []


@pytest.fixture
def drawn(monkeypatch):
    """Keep the figures instead of writing them."""
    _SEEN.clear()
    for module in (sod_figures, sedov_figures):
        monkeypatch.setattr(module, "save_png", lambda fig, path: _SEEN.append(fig))
    monkeypatch.setattr(glass_plots, "_save", lambda fig, path: _SEEN.append(fig))
    return _SEEN


def _scored(scene, snap):
    return score.score_snapshot(snap, scenes.scene_for_snapshot(snap, scenes.validate_scene(scene), "snap"))


def _lines(ax, word):
    return [ln for ln in ax.get_lines() if word in str(ln.get_label())]


@pytest.mark.parametrize("dim, n", [(3, 24), (1, 400)])
def test_sedov_figure_draws_the_kernel_smoothed_reference(drawn, dim, n):
    scene = sedov_scene(n ** dim, dim=dim)
    result = _scored(scene, sedov_snapshot(scene, 0.04, n))
    plots.snapshot_figure(result, "x.png", {"snapshot": "x"}, "pass")
    radial = drawn[0].axes[0]
    smoothed = _lines(radial, "smoothed")
    assert len(smoothed) == 1
    # the line is the metric's reference: its peak is the one peak_compression_ratio divides by
    peak = result.details["peak_compression_exact_smoothed"] * scene["rho0"]
    assert np.max(smoothed[0].get_ydata()) == pytest.approx(peak, rel=1e-9)
    assert "code length" in radial.get_xlabel() or "code length" in drawn[0].axes[1].get_xlabel()
    side = drawn[0].axes[2]  # the particles panel: never empty
    assert side.get_lines() or side.collections
    if dim == 1:
        xs = np.concatenate([ln.get_xdata() for ln in side.get_lines()])
        assert xs.min() < 0 < xs.max()  # both sides of the planar blast


def test_sod_figure_says_units_and_what_a_residual_is(drawn):
    scene = sod_scene(400)
    t = 0.5 * scene["valid_until"]
    plots.snapshot_figure(_scored(scene, sod_snapshot(scene, t, 400)), "x.png", {"snapshot": "x"}, "pass")
    fig = drawn[0]
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert any("resid" not in lab and "mean − exact" in lab and "rho_L" in lab for lab in labels)
    assert all("resid." not in lab for lab in labels)
    notes = " ".join(t.get_text() for t in fig.texts)
    assert "kg/m³" in notes and "kpc" in notes


def test_glass_before_and_after_have_their_own_y_axes_and_no_steps_no_history(drawn, tmp_path):
    rng = np.random.default_rng(0)
    pos = rng.uniform(-0.5, 0.5, (500, 2))
    before = (pos, 1.0 + 0.1 * rng.standard_normal(500))
    after = (pos, 1.0 + 0.001 * rng.standard_normal(500))
    glass_plots.density_before_after("d.png", before, after)
    ax0, ax1 = drawn[0].axes[:2]
    assert np.ptp(ax1.get_ylim()) < 0.1 * np.ptp(ax0.get_ylim())  # "after" is not a flat line
    assert glass_plots.vrms_history("v.png", [{"step": 0, "vrms": 0.0, "density_noise": 0.1}]) is False
    assert len(drawn) == 1


def test_relax_steps_0_writes_no_history_figure(tmp_path, capsys):
    out = tmp_path / "g.tipsy"
    (tmp_path / "g_vrms.png").write_bytes(b"from an earlier run")
    with pytest.raises(SystemExit) as stop:
        cli.main(["relax", "--shape", "8,8", "--box", "1,1", "--steps", "0", "-o", str(out)])
    assert stop.value.code == 0
    assert not (tmp_path / "g_vrms.png").exists() and (tmp_path / "g_density.png").is_file()
    assert "no relaxation history figure" in capsys.readouterr().out


def test_analytic_title_names_the_sidecar_not_its_folder(tmp_path):
    path = tmp_path / "deep" / "sim.json"
    path.parent.mkdir()
    scene = sod_scene(100)
    path.write_text(json.dumps(scene))
    profile = sod_profile(0.1, None, None, 50, sidecar=path)
    assert "sim.json" in profile.title and str(tmp_path) not in profile.title


def _record(name, metrics, bounds, verdict="pass"):
    return {"case": name, "scene": {"test": "sod", "dim": 1}, "n_particles": 100, "verdict": verdict,
            "metrics": metrics, "bounds": bounds, "failed": [k for k in bounds if verdict == "fail"], "error": "",
            "cost": {"total_wall_seconds": 1.0, "total_cpu_seconds": 1.0}, "stages": {}, "files": []}


def test_suite_page_has_one_column_for_all_bounds_and_full_size_figures(tmp_path):
    many = {f"metric_{k}": 0.1 * k for k in range(30)}
    records = [_record("a", many, {f"metric_{k}": 1.0 for k in range(12)}),
               _record("b", many, {f"metric_{k}": 1.0 for k in range(12, 30)}, "fail")]
    (tmp_path / "a" / "figures").mkdir(parents=True)
    from PIL import Image
    Image.new("RGB", (1500, 900), "white").save(tmp_path / "a" / "figures" / "sim.00010.png")
    summary = {"suite": "s", "description": "d", "verdict": "fail", "wall_seconds": 2.0, "engine": "sphtest",
               "cases": records, "orders": []}
    page = suite_report.write_index(tmp_path, summary, "table").read_text()
    head = page[page.index("<h2"):page.index("</table>")]
    assert head.count("<th>") <= 8  # the same columns whatever the bounds: the table fits the page
    assert "FAIL metric_12 = 1.2 (max 1)" in page
    assert "max-width: 36em" not in page and "max-width: 100%" in page
    assert str(tmp_path) not in page and 'src="a/figures/sim.00010.png"' in page
