"""Sod metrics: a snapshot against the exact periodic tube.

Inside the valid window (where the periodic tube's second interface has not reached,
less a kernel support 2h that the run feels its waves earlier, and |x - x0| < Lx/4 as
in the thesis):

- ``L1_rho``, ``L1_P``, ``L1_v``, ``L1_u``: mean over the particles of |q_i - q(x_i)|,
  normalised by rho_L, P_L, c_L (the left sound speed) and P_L/rho_L, so they compare
  across unit systems; ``L1_*_binned``: the same for the bin means (bins one h_L
  wide) against the exact value at the bin centre.
- ``shock_pos_err``, ``contact_pos_err``, ``rarefaction_head_err``,
  ``rarefaction_tail_err``: measured minus exact position **in units of h_L**, the
  left smoothing length (Tipsy hsmooth = fBall/2, median over the undisturbed left
  gas; the left interparticle spacing (m/rho_L)^(1/dim) when the snapshot has no
  hsmooth) -- except ``shock_pos_err`` (and ``shock_width``), in units of **h_R**,
  the same for the unshocked gas ahead of the shock, which sets the resolution
  there (with equal masses h_R = 2 h_L in 3D, 8 h_L in 1D; measured on the unshocked
  gas of the whole valid tube, else h_L scaled by (m/rho)^(1/dim)). A position is
  where the binned density crosses a level: the shock the midpoint of rho*_R and
  rho_R, the contact the midpoint of rho*_L and rho*_R, the rarefaction head and tail
  2% of the fan's jump below rho_L and above rho*_L (on a running mean over >= 16
  particles instead of bins). The exact position is the same estimator on the exact
  density at the same particles in the same bins, so the estimator's own bias
  cancels; the analytic positions are in the details.
- ``plateau_rho_err``, ``plateau_P_err``, ``plateau_v_err``: relative error of the
  mean over the middle half of the two star plateaus (the larger of the two, signed).
- ``P_blip``: max |P_bin - P*| / P* within 3 h_L of the contact.
- ``v_noise``, ``shock_width``, ``pairing_fraction``: the detectors of
  :mod:`sphtest.scoring.detectors` (post-shock velocity scatter over c_L, shock width
  in h_R, fraction of particles in pairs).

Resolution and measurability. ``details["resolution"]`` holds ``window`` (the
compared window in h_L) and ``star`` (the star region, contact to shock, in h_R: how
far the waves have separated). A metric whose estimator has nothing to measure at
this resolution -- the waves not apart yet (star region < 1 h_R; left plateau < 2.5
h_L), a shock width before a post-shock plateau can form (< 5 h_R) or with the shock
leaving the window, a feature the estimator does not find on the exact solution
sampled the same way -- is None with the reason in ``details["unmeasurable"]``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ...errors import UserError
from ...scoring import detectors
from ...scoring.snapshot import OutsideValidity, Particles, Score, finite_or_none, pairing_fraction, smoothing_length
from . import exact as riemann

# Every metric the score reports (a value may be None where it cannot be measured).
METRICS = (
    "L1_rho", "L1_P", "L1_v", "L1_u", "L1_rho_binned", "L1_P_binned", "L1_v_binned", "L1_u_binned",
    "shock_pos_err", "contact_pos_err", "rarefaction_head_err", "rarefaction_tail_err",
    "plateau_rho_err", "plateau_P_err", "plateau_v_err", "P_blip", "v_noise", "shock_width",
    "pairing_fraction", "bad_particles",
)
QUANTITIES = ("rho", "P", "v", "u")
# What each metric is measured in, for figures and pages (the module docstring says how).
METRIC_UNITS = {
    **{f"L1_{q}{b}": f"in {n}" for q, n in (("rho", "rho_L"), ("P", "P_L"), ("v", "c_L"), ("u", "P_L/rho_L"))
       for b in ("", "_binned")},
    "shock_pos_err": "in h_R", "shock_width": "in h_R", "contact_pos_err": "in h_L",
    "rarefaction_head_err": "in h_L", "rarefaction_tail_err": "in h_L", "plateau_rho_err": "relative",
    "plateau_P_err": "relative", "plateau_v_err": "relative", "P_blip": "of P*", "v_noise": "in c_L",
}

# Levels of the rarefaction head/tail estimators, as fractions of the fan's density jump.
_RAREFACTION_LEVEL = 0.02
_FAN_MIN_PARTICLES = 16
# The Sod comparison stays within this fraction of the tube from the main interface.
_SOD_HALF_WINDOW = 0.25
# Contact-blip search half-width, in h_L.
_BLIP_HALF_WIDTH = 3.0
# Measurability: below these the estimators have nothing to measure and the metric is
# None with the reason in details["unmeasurable"] (not the same as a run failing it).
# The star region (contact -> shock) in h_R for shock/contact positions, plateaus,
# P_blip and v_noise; the shock this far inside the window for its position; the width
# detector needs a post-shock plateau, so a wider star region and room ahead.
_MIN_STAR_H = 1.0
_SHOCK_EDGE_H = 1.0
# The left star plateau (fan tail -> contact) in h_L for the tail position and the left
# plateau (about 1 h_R in 2D/3D, where h_R ~ 2.5 h_L).
_MIN_LEFT_H = 2.5
_SHOCK_WIDTH_STAR_H = 5.0
_SHOCK_WIDTH_EDGE_H = 3.0


def sod_tube(scene: dict) -> riemann.PeriodicTube:
    """The scene's periodic tube as an exact two-interface Riemann problem."""
    left = riemann.State(scene["left"]["rho"], scene["left"]["v"], scene["left"]["P"])
    right = riemann.State(scene["right"]["rho"], scene["right"]["v"], scene["right"]["P"])
    return riemann.PeriodicTube(left, right, float(scene["gamma"]), length=float(scene["box"][0]),
                                x0=float(scene["interfaces"][0]))


def sod_window(scene: dict, t: float) -> tuple[float, float]:
    """The x range compared at elapsed time ``t``: the tube's valid window within |x - x0| < Lx/4."""
    tube = sod_tube(scene)
    limit = min(tube.valid_until(), float(scene["valid_until"]))
    if t > limit:
        raise OutsideValidity(f"{scene.get('snapshot', 'snapshot')}: elapsed time {t:.6g} is after the "
                              f"tube's waves meet (valid until {limit:.6g}); expected t <= {limit:.6g}")
    lo, hi = tube.valid_window(t)
    x0, length = tube.x0, tube.length
    return max(lo, x0 - _SOD_HALF_WINDOW * length), min(hi, x0 + _SOD_HALF_WINDOW * length)


@dataclass
class TubeSample:
    """One snapshot laid against the exact tube: waves, window, smoothing lengths, compared particles."""

    tube: riemann.PeriodicTube
    t: float
    dim: int
    x: np.ndarray                   # x wrapped into [x0 - L/2, x0 + L/2)
    x_head: float                   # exact wave positions at t
    x_tail: float
    x_contact: float
    x_shock: float
    standard: bool                  # a left rarefaction and a right shock (Sod)
    lo: float = 0.0                 # the compared window
    hi: float = 0.0
    h_left: float = 0.0
    h_left_from: str = ""
    h_right: float = 0.0
    h_right_from: str = ""
    sel: np.ndarray | None = None   # particles in the window
    run: dict = field(default_factory=dict)     # {quantity: run values in the window}
    exact: dict = field(default_factory=dict)   # {quantity: exact values at the same x}
    norms: dict = field(default_factory=dict)   # {quantity: its normalisation}

    @property
    def sol(self):
        return self.tube.main

    @property
    def xw(self) -> np.ndarray:
        return self.x[self.sel]


def _sample(p: Particles, scene: dict, t: float) -> TubeSample:
    """The exact waves, the smoothing lengths h_L and h_R and the compared window of a snapshot."""
    tube = sod_tube(scene)
    sol = tube.main
    x0, length = tube.x0, tube.length
    lo, hi = sod_window(scene, t)
    # x relative to the tube, wrapped into [x0 - L/2, x0 + L/2).
    x = np.mod(p.pos[:, 0] - x0 + 0.5 * length, length) - 0.5 * length + x0
    standard = sol.left_wave.kind == "rarefaction" and sol.right_wave.kind == "shock"
    s = TubeSample(tube, t, int(scene["dim"]), x, x0 + sol.left_wave.head * t, x0 + sol.left_wave.tail * t,
                   x0 + sol.u_star * t, x0 + sol.right_wave.head * t, standard, lo, hi)
    sel = (x >= lo) & (x < hi)
    undisturbed = sel & (x < s.x_head)
    s.h_left, s.h_left_from = smoothing_length(p, undisturbed if np.any(undisturbed) else sel, tube.left.rho, s.dim)
    valid_lo, valid_hi = tube.valid_window(t)
    s.h_right, s.h_right_from = _h_right(p, s, valid_lo, valid_hi)
    # The run feels the other interface's waves a kernel support (2h) before the exact
    # solution's valid region ends: keep the compared window that far inside it.
    s.lo, s.hi = max(lo, valid_lo + 2.0 * s.h_left), min(hi, valid_hi - 2.0 * s.h_right)
    s.sel = (x >= s.lo) & (x < s.hi)
    if np.count_nonzero(s.sel) < 4:
        raise UserError(f"{scene.get('snapshot', 'snapshot')}: only {np.count_nonzero(s.sel)} particles in the "
                        f"valid window [{s.lo:.6g}, {s.hi:.6g}); expected a resolved tube")
    _fill_profiles(p, s)
    return s


def _h_right(p: Particles, s: TubeSample, valid_lo: float, valid_hi: float) -> tuple[float, str]:
    """h_R, for the unshocked gas ahead of the shock.

    Measured on that gas anywhere in the valid tube (late on the shock reaches the
    window's edge), a smoothing length clear of the shock and of the other interface's
    waves; when none is left, h_L scaled by (m/rho)^(1/dim) (equal neighbour numbers).
    """
    x, L, R = s.x, s.tube.left, s.tube.right
    valid = (x >= valid_lo) & (x < valid_hi)
    m_left = np.median(p.mass[valid & (x < s.x_head)]) if np.any(valid & (x < s.x_head)) else np.median(p.mass)
    m_right = np.median(p.mass[valid & (x > s.x_contact)]) if np.any(valid & (x > s.x_contact)) else m_left
    h_scaled = float(s.h_left * (m_right / R.rho / (m_left / L.rho)) ** (1.0 / s.dim))
    ahead = (x > s.x_shock + h_scaled) & (x < valid_hi - h_scaled) & (p.h > 0)
    if s.standard and np.count_nonzero(ahead) >= 4:
        return float(np.median(p.h[ahead])), "hsmooth"
    return h_scaled, "h_left scaled by (m/rho)^(1/dim)"


def _fill_profiles(p: Particles, s: TubeSample) -> None:
    sel, L = s.sel, s.tube.left
    s.run = {"rho": p.rho[sel], "P": p.P[sel], "v": p.vel[sel, 0], "u": p.u[sel]}
    ex = s.tube.profile(s.xw, s.t)
    s.exact = {"rho": ex["rho"], "P": ex["p"], "v": ex["u"], "u": ex["e"]}
    s.norms = {"rho": L.rho, "P": L.p, "v": L.sound_speed(float(s.tube.gamma)), "u": L.p / L.rho}


@dataclass
class Binned:
    """The window in bins one h_L wide: run means and spreads, exact values at the centres."""

    edges: np.ndarray
    centres: np.ndarray
    means: dict                     # {quantity: (mean, std)}
    exact_centre: dict              # {quantity: exact value at the bin centres}
    exact_binned_rho: np.ndarray    # the exact density at the particles, binned as the run's


def _l1_errors(s: TubeSample, metrics: dict) -> Binned:
    """L1 errors of the particles and of the bin means; returns the bins."""
    xw = s.xw
    for q in QUANTITIES:
        metrics[f"L1_{q}"] = float(np.mean(np.abs(s.run[q] - s.exact[q]))) / s.norms[q]
    nb = max(int(math.floor((s.hi - s.lo) / s.h_left)), 8)
    edges = s.lo + (s.hi - s.lo) * np.arange(nb + 1) / nb
    centres = 0.5 * (edges[:-1] + edges[1:])
    ex_c = s.tube.profile(centres, s.t)
    exact_centre = {"rho": ex_c["rho"], "P": ex_c["p"], "v": ex_c["u"], "u": ex_c["e"]}
    means = {}
    for q in QUANTITIES:
        _, count, mean, std = detectors.binned(xw, s.run[q], edges)
        means[q] = (mean, std)
        ok = count > 0
        metrics[f"L1_{q}_binned"] = float(np.mean(np.abs(mean[ok] - exact_centre[q][ok]))) / s.norms[q]
    _, _, exact_binned_rho, _ = detectors.binned(xw, s.exact["rho"], edges)
    return Binned(edges, centres, means, exact_centre, exact_binned_rho)


def _closest_falling_crossing(xc, q, level, lo, hi, target):
    """The falling crossing of ``level`` in [lo, hi] closest to ``target`` (None if none)."""
    pos, direction = detectors.level_crossings(xc, q, level)
    pos = pos[(direction < 0) & (pos >= lo) & (pos <= hi)]
    if not len(pos):
        return None
    return float(pos[np.argmin(np.abs(pos - target))])


@dataclass
class Separation:
    """How far the waves have separated, in the smoothing lengths that resolve them, and why not enough."""

    star_h: float                   # contact to shock, in h_R
    left_h: float                   # fan tail to contact, in h_L
    edge_h: float                   # shock to the window's edge, in h_R
    separated: bool
    left_formed: bool
    star_reason: str
    left_reason: str


def _separation(s: TubeSample) -> Separation:
    t = s.t
    star_h = (s.x_shock - s.x_contact) / s.h_right
    left_h = (s.x_contact - s.x_tail) / s.h_left
    edge_h = (s.hi - s.x_shock) / s.h_right
    when = t * _MIN_STAR_H / star_h if star_h > 0 else math.inf
    star_reason = (f"the star region (contact to shock) is {star_h:.3g} h_R wide at t = {t:.4g}: contact "
                   f"and shock are not apart yet (needs {_MIN_STAR_H:g} h_R, from t = {when:.3g})")
    left_reason = (f"the left star plateau (fan tail to contact) is {left_h:.3g} h_L wide at t = {t:.4g} "
                   f"(needs {_MIN_LEFT_H:g} h_L, from t = "
                   f"{t * _MIN_LEFT_H / left_h if left_h > 0 else math.inf:.3g})")
    return Separation(star_h, left_h, edge_h, star_h >= _MIN_STAR_H, left_h >= _MIN_LEFT_H, star_reason,
                      left_reason)


def _wave_positions(s: TubeSample, bins: Binned, metrics: dict, unmeasurable: dict, details: dict) -> dict:
    """Shock, contact and rarefaction head/tail: measured minus exact position; returns the measured ones."""
    sol, L, R = s.sol, s.tube.left, s.tube.right
    jump = L.rho - sol.rho_star_left
    mid_cs, mid_tc, mid_ht = (0.5 * (s.x_contact + s.x_shock), 0.5 * (s.x_tail + s.x_contact),
                              0.5 * (s.x_head + s.x_tail))
    # Search 10 smoothing lengths around a feature; ahead of the shock h can be far
    # larger than h_L (in 1D, 8 times at equal masses).
    reach = 10.0 * max(s.h_left, s.h_right)
    features = {
        "shock": (0.5 * (sol.rho_star_right + R.rho), mid_cs, min(s.hi, s.x_shock + reach), s.x_shock),
        "contact": (0.5 * (sol.rho_star_left + sol.rho_star_right), mid_tc, mid_cs, s.x_contact),
        "rarefaction_head": (L.rho - _RAREFACTION_LEVEL * jump, max(s.lo, s.x_head - reach), mid_ht, s.x_head),
        "rarefaction_tail": (sol.rho_star_left + _RAREFACTION_LEVEL * jump, mid_ht, mid_tc, s.x_tail),
    }
    # The fan's 2% levels sit close to the plateaus, so glass noise matters there: a
    # running mean over k particles (at least 16, about one h_L's worth) instead of bins.
    xw = s.xw
    k = max(_FAN_MIN_PARTICLES, int(round(len(xw) * s.h_left / (s.hi - s.lo))))
    x_fan, rho_fan = detectors.running_mean(xw, s.run["rho"], k)
    _, exact_fan = detectors.running_mean(xw, s.exact["rho"], k)
    details["fan_running_mean_particles"] = k
    measured = {}
    for name, (level, a, b, target) in features.items():
        fan = name.startswith("rarefaction")
        xc, run_q, ref_q = (x_fan, rho_fan, exact_fan) if fan else (bins.centres, bins.means["rho"][0],
                                                                     bins.exact_binned_rho)
        got = _closest_falling_crossing(xc, run_q, level, a, b, target)
        ref = _closest_falling_crossing(xc, ref_q, level, a, b, target)
        measured[name] = got
        key = "shock_pos_err" if name == "shock" else ("contact_pos_err" if name == "contact" else f"{name}_err")
        scale = s.h_right if name == "shock" else s.h_left
        metrics[key] = None if got is None or ref is None else (got - ref) / scale
        # Not measurable (rather than failed) when the estimator cannot find the feature
        # on the exact solution itself, sampled at the same particles the same way.
        if ref is None:
            unmeasurable[key] = (f"the exact profile, sampled and averaged as the run's, has no {name} "
                                 f"crossing at t = {s.t:.4g}: the feature is not resolved yet")
    return measured


def _positions_measurable(s: TubeSample, sep: Separation, unmeasurable: dict) -> None:
    if not sep.left_formed:
        unmeasurable["rarefaction_tail_err"] = sep.left_reason
    if not sep.separated:
        unmeasurable["shock_pos_err"] = unmeasurable["contact_pos_err"] = sep.star_reason
    elif sep.edge_h < _SHOCK_EDGE_H:
        unmeasurable["shock_pos_err"] = (f"the shock is {sep.edge_h:.3g} h_R from the compared window's edge at "
                                         f"t = {s.t:.4g} (needs {_SHOCK_EDGE_H:g} h_R): it is leaving the window")


def _plateaus(s: TubeSample, sep: Separation, metrics: dict, unmeasurable: dict, details: dict) -> None:
    """Star plateaus: relative error of the mean over the middle half of [tail, contact] and [contact, shock]."""
    sol, xw = s.sol, s.xw
    plateaus = {"left": (s.x_tail, s.x_contact, sol.rho_star_left),
                "right": (s.x_contact, s.x_shock, sol.rho_star_right)}
    worst = {"rho": None, "P": None, "v": None}
    signed = {}
    # A side counts once it is formed (_MIN_LEFT_H h_L left, _MIN_STAR_H h_R right).
    wide = {"left": sep.left_formed, "right": sep.separated}
    for side, (a, b, rho_star) in plateaus.items():
        if not wide[side]:
            continue
        w = b - a
        inner = (xw >= a + 0.25 * w) & (xw < b - 0.25 * w)
        if not np.any(inner):
            continue
        for q, ref in (("rho", rho_star), ("P", sol.p_star), ("v", sol.u_star)):
            err = float(np.mean(s.run[q][inner])) / ref - 1.0
            signed[f"{q}_{side}"] = err
            if worst[q] is None or abs(err) > abs(worst[q]):
                worst[q] = err
    metrics["plateau_rho_err"], metrics["plateau_P_err"], metrics["plateau_v_err"] = \
        worst["rho"], worst["P"], worst["v"]
    details["plateau_errors"] = signed
    if worst["rho"] is None:
        why = (f"{sep.star_reason}; {sep.left_reason}" if not any(wide.values()) else
               f"no particle in the middle half of a formed star plateau at t = {s.t:.4g}")
        for q in ("rho", "P", "v"):
            unmeasurable[f"plateau_{q}_err"] = why


def _blip_and_noise(p: Particles, s: TubeSample, bins: Binned, sep: Separation, metrics: dict,
                    unmeasurable: dict) -> None:
    """The pressure blip at the contact and the post-shock velocity scatter."""
    sol = s.sol
    near = np.abs(bins.centres - s.x_contact) <= _BLIP_HALF_WIDTH * s.h_left
    p_bins = bins.means["P"][0][near]
    p_bins = p_bins[np.isfinite(p_bins)]
    metrics["P_blip"] = float(np.max(np.abs(p_bins - sol.p_star)) / sol.p_star) if len(p_bins) else None
    w4 = s.x_shock - s.x_contact
    noise = detectors.velocity_noise(s.xw, p.vel[s.sel, :s.dim], (s.x_contact + 0.25 * w4, s.x_shock - 0.25 * w4),
                                     sol.u_star, c=s.norms["v"])
    metrics["v_noise"] = finite_or_none(noise.value)
    if sep.separated and not noise.details.get("n"):
        unmeasurable["v_noise"] = (f"no particle of the compared window in the middle half of the star region "
                                   f"at t = {s.t:.4g}")
    if not sep.separated:
        unmeasurable["P_blip"] = unmeasurable["v_noise"] = sep.star_reason


def _shock_width(p: Particles, s: TubeSample, sep: Separation, metrics: dict, unmeasurable: dict,
                 details: dict) -> None:
    """The shock's width in h_R (:func:`detectors.shock_width`), measurable once a post-shock plateau can form."""
    t = s.t
    if sep.star_h < _SHOCK_WIDTH_STAR_H:
        unmeasurable["shock_width"] = (f"the star region is {sep.star_h:.3g} h_R wide at t = {t:.4g}: the width "
                                       f"detector needs a post-shock plateau (a star region of "
                                       f"{_SHOCK_WIDTH_STAR_H:g} h_R, from t = "
                                       f"{t * _SHOCK_WIDTH_STAR_H / sep.star_h if sep.star_h > 0 else math.inf:.3g})")
    elif sep.edge_h < _SHOCK_WIDTH_EDGE_H:
        unmeasurable["shock_width"] = (f"the shock is {sep.edge_h:.3g} h_R from the compared window's edge at "
                                       f"t = {t:.4g}: the width needs {_SHOCK_WIDTH_EDGE_H:g} h_R of "
                                       "unshocked gas ahead of it")
    xw = s.xw
    reach = 10.0 * max(s.h_left, s.h_right)
    front = (xw >= 0.5 * (s.x_contact + s.x_shock)) & (xw < min(s.hi, s.x_shock + reach))
    if np.count_nonzero(front) >= 4:
        width = detectors.shock_width(xw[front], s.run["rho"][front], s.h_right, rho_pre=s.tube.right.rho,
                                      rho_post=s.sol.rho_star_right)
        metrics["shock_width"] = finite_or_none(width.value)
        details["shock_plateau_reached"] = width.details["plateau_reached"]
    else:
        metrics["shock_width"] = None


def _base_details(s: TubeSample, bins: Binned) -> dict:
    sol = s.sol
    return {"window": [s.lo, s.hi], "h_left": s.h_left, "h_left_from": s.h_left_from,
            "length_units": {"shock_pos_err": "h_right", "shock_width": "h_right", "other positions": "h_left"},
            "n_window": int(np.count_nonzero(s.sel)), "bin_width": (s.hi - s.lo) / (len(bins.edges) - 1),
            "exact_positions": {"rarefaction_head": s.x_head, "rarefaction_tail": s.x_tail,
                                "contact": s.x_contact, "shock": s.x_shock},
            "p_star": sol.p_star, "u_star": sol.u_star,
            "rho_star_left": sol.rho_star_left, "rho_star_right": sol.rho_star_right}


def _wave_metrics(p: Particles, s: TubeSample, bins: Binned, metrics: dict, unmeasurable: dict, details: dict,
                  resolution: dict) -> dict:
    """Every metric of the waves of a left rarefaction and a right shock; returns the measured positions."""
    details["h_right"], details["h_right_from"] = s.h_right, s.h_right_from
    sep = _separation(s)
    resolution["star"] = sep.star_h
    details["star_region_h_right"], details["left_plateau_h_left"] = sep.star_h, sep.left_h
    details["shock_to_window_edge_h_right"] = sep.edge_h
    measured = _wave_positions(s, bins, metrics, unmeasurable, details)
    _positions_measurable(s, sep, unmeasurable)
    details["measured_positions"] = measured
    _plateaus(s, sep, metrics, unmeasurable, details)
    _blip_and_noise(p, s, bins, sep, metrics, unmeasurable)
    _shock_width(p, s, sep, metrics, unmeasurable, details)
    return measured


def _figure_arrays(s: TubeSample, bins: Binned, measured: dict, details: dict) -> dict:
    """Arrays for the figure: particles, bins, the exact line, wave positions."""
    line_x = np.linspace(s.lo, s.hi, 2000)
    line = s.tube.profile(line_x, s.t)
    return {"x": s.xw, "run": s.run, "exact": s.exact, "centres": bins.centres, "bins": bins.means,
            "norms": s.norms, "exact_centre": bins.exact_centre,
            "line_x": line_x, "line": {"rho": line["rho"], "P": line["p"], "v": line["u"], "u": line["e"]},
            "waves": s.sol.waves(), "measured": measured, "exact_positions": details["exact_positions"],
            "window": [s.lo, s.hi]}


def score_sod(p: Particles, scene: dict, t: float) -> Score:
    """Sod metrics at elapsed time ``t`` > 0 (see the module docstring)."""
    if not t > 0:
        raise ValueError("the Sod comparison needs an elapsed time > 0")
    s = _sample(p, scene, t)
    metrics: dict = {}
    # Resolution of this snapshot (the variables the preset bounds scale with) and the
    # metrics its estimators cannot measure at it, with the reason.
    resolution = {"window": (s.hi - s.lo) / s.h_left}
    unmeasurable: dict = {}
    bins = _l1_errors(s, metrics)
    details = _base_details(s, bins)
    measured = {}
    if s.standard:
        measured = _wave_metrics(p, s, bins, metrics, unmeasurable, details, resolution)
    else:
        details["note"] = (f"wave pattern {s.sol.left_wave.kind}|{s.sol.right_wave.kind}: the position, plateau "
                           "and blip metrics are defined for a left rarefaction and a right shock (Sod)")
    metrics["pairing_fraction"] = pairing_fraction(p, scene, s.dim)
    for name in unmeasurable:
        metrics[name] = None
    details["resolution"] = resolution
    details["unmeasurable"] = unmeasurable
    profile = _figure_arrays(s, bins, measured, details)
    profile["units"] = scene.get("units")  # the figure says what a code unit is
    return Score("sod", t, {k: finite_or_none(v) for k, v in metrics.items()}, details, profile)
