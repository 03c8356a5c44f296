"""Stability detectors: one number per symptom of a broken SPH run, and a verdict.

Each detector takes plain arrays (or a snapshot), returns a :class:`Detection`
(``value``, ``threshold``, ``passed``, ``details``) and is cheap enough to run on
every output. The symptoms are those of the thesis's chapter 4: several blasts
instead of one (``sphericity``), particles clumping in pairs (``pairing``), a
noisy post-shock flow (``velocity_noise``), a shock smeared over many smoothing
lengths or never reaching its plateau (``shock_width``), particles flying across
the box in one output (``escaped_particles``), energy not conserved
(``energy_drift``), NaN or negative fields (``bad_fields``).

The profile helpers (``binned``, ``running_mean``, ``level_crossings``, ``outer_crossing``) are
shared with the problems' metrics (``problems/<name>/metrics.py``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from ..engine.threads import thread_ceiling

# Sub-arrays of this many particles when assigning particles to direction cones.
_CHUNK = 1 << 18


@dataclass
class Detection:
    """A detector's result: ``passed`` is ``value <= threshold`` unless the detector says otherwise."""

    name: str
    value: float
    threshold: float
    passed: bool
    details: dict = field(default_factory=dict)

    @property
    def verdict(self) -> str:
        return "pass" if self.passed else "fail"

    def as_dict(self) -> dict:
        return {"name": self.name, "value": self.value, "threshold": self.threshold,
                "verdict": self.verdict, "details": self.details}


# ------------------------------------------------------------------ profile helpers

def binned(x, q, edges):
    """Per-bin count, mean and standard deviation of ``q`` over bins ``edges`` of ``x``.

    Returns ``(centres, count, mean, std)``; empty bins have mean and std NaN.
    """
    x = np.asarray(x, dtype=float)
    q = np.asarray(q, dtype=float)
    edges = np.asarray(edges, dtype=float)
    nb = len(edges) - 1
    idx = np.searchsorted(edges, x, side="right") - 1
    ok = (idx >= 0) & (idx < nb)
    idx, qq = idx[ok], q[ok]
    count = np.bincount(idx, minlength=nb).astype(float)
    total = np.bincount(idx, weights=qq, minlength=nb)
    total2 = np.bincount(idx, weights=qq * qq, minlength=nb)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(count > 0, total / count, np.nan)
        var = np.where(count > 0, total2 / count - mean * mean, np.nan)
    std = np.sqrt(np.clip(var, 0.0, None))
    return 0.5 * (edges[:-1] + edges[1:]), count, mean, std


def running_mean(x, q, k: int):
    """Means of x and q over windows of ``k`` consecutive particles in x order.

    A profile without bin edges: it commutes with shifts of the particles, and its
    noise falls as 1/sqrt(k).
    """
    order = np.argsort(x, kind="stable")
    k = max(1, min(int(k), len(order)))
    window = np.full(k, 1.0 / k)
    return (np.convolve(np.asarray(x, dtype=float)[order], window, mode="valid"),
            np.convolve(np.asarray(q, dtype=float)[order], window, mode="valid"))


def level_crossings(xc, q, level):
    """Where the piecewise-linear profile (xc, q) crosses ``level``, skipping NaN points.

    Returns ``(positions, directions)``: direction -1 where q falls through the level
    with increasing x, +1 where it rises.
    """
    xc = np.asarray(xc, dtype=float)
    q = np.asarray(q, dtype=float)
    ok = np.isfinite(q)
    xc, q = xc[ok], q[ok]
    if len(xc) < 2:
        return np.empty(0), np.empty(0, dtype=int)
    d = q - level
    above = d >= 0
    i = np.nonzero(above[:-1] != above[1:])[0]
    frac = d[i] / (d[i] - d[i + 1])
    pos = xc[i] + frac * (xc[i + 1] - xc[i])
    direction = np.where(above[i], -1, 1)
    return pos, direction


def outer_crossing(xc, q, level):
    """The largest x where the profile falls through ``level`` (NaN if it never does)."""
    pos, direction = level_crossings(xc, q, level)
    pos = pos[direction < 0]
    return float(pos.max()) if len(pos) else math.nan


def min_image(d, box):
    """Minimum-image separations along axes with a positive period ``box[k]`` (0: not periodic)."""
    d = np.array(d, dtype=float, copy=True)
    for k, length in enumerate(box[: d.shape[1]]):
        if length and length > 0:
            d[:, k] -= length * np.round(d[:, k] / length)
    return d


def radii(pos, centre, box, dim: int) -> np.ndarray:
    """Distances of ``pos`` from ``centre`` in the first ``dim`` axes, by the minimum image."""
    d = min_image(np.asarray(pos)[:, :dim] - np.asarray(centre[:dim]), box)
    return np.sqrt(np.sum(d * d, axis=1))


def used_dimensions(pos, dim=None) -> int:
    """``dim`` if given, else the number of leading coordinates that are not all zero."""
    if dim is not None:
        return int(dim)
    pos = np.asarray(pos)
    nonzero = [bool(np.any(pos[:, k] != 0)) for k in range(pos.shape[1])]
    return max(1, max((k + 1 for k, nz in enumerate(nonzero) if nz), default=1))


def fibonacci_directions(n: int) -> np.ndarray:
    """``n`` nearly uniform unit vectors on the sphere (Fibonacci lattice)."""
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    phi = math.pi * (1.0 + math.sqrt(5.0)) * i
    s = np.sqrt(1.0 - z * z)
    return np.column_stack([s * np.cos(phi), s * np.sin(phi), z])


def direction_cones(d, dim: int, n: int) -> np.ndarray:
    """Index of the direction cone of each separation ``d`` (N, dim): sectors in 2D, Fibonacci cells in 3D."""
    if dim == 1:
        return (d[:, 0] >= 0).astype(int)
    if dim == 2:
        theta = np.arctan2(d[:, 1], d[:, 0])
        return np.minimum((theta + math.pi) / (2 * math.pi) * n, n - 1).astype(int)
    dirs = fibonacci_directions(n).astype(np.float32)
    out = np.empty(len(d), dtype=int)
    for start in range(0, len(d), _CHUNK):
        chunk = d[start:start + _CHUNK].astype(np.float32)
        out[start:start + _CHUNK] = np.argmax(chunk @ dirs.T, axis=1)
    return out


def radial_shock_radius(r, rho, dr: float, rho_ambient: float, r_max: float | None = None):
    """Shock radius of a radial profile: the outer crossing of half the binned peak over ambient.

    Bins of width ``dr`` out to ``r_max`` (default max r). Returns ``(radius, peak)``.
    """
    r = np.asarray(r, dtype=float)
    r_max = float(r.max()) if r_max is None else r_max
    nb = max(int(math.ceil(r_max / dr)), 2)
    centres, count, mean, _ = binned(r, rho, np.arange(nb + 1) * dr)
    if not np.any(count > 0):
        return math.nan, math.nan
    peak = float(np.nanmax(mean))
    level = rho_ambient + 0.5 * (peak - rho_ambient)
    return outer_crossing(centres, mean, level), peak


def peak_position(xc, q) -> tuple[float, float]:
    """Position and value of a binned profile's maximum, refined by a parabola through
    the largest bin and its two neighbours (sub-bin accuracy). NaN bins are ignored."""
    q = np.asarray(q, dtype=float)
    if not np.any(np.isfinite(q)):
        return math.nan, math.nan
    k = int(np.nanargmax(q))
    if 0 < k < len(q) - 1 and np.all(np.isfinite(q[k - 1:k + 2])):
        a, b, c = q[k - 1], q[k], q[k + 1]
        denom = a - 2.0 * b + c
        if denom < 0:
            shift = 0.5 * (a - c) / denom
            return float(xc[k] + shift * (xc[k + 1] - xc[k])), float(b - 0.25 * (a - c) * shift)
    return float(xc[k]), float(q[k])


def radial_peak_radius(r, rho, dr: float, r_max: float | None = None) -> tuple[float, float]:
    """Shock radius as the position of the binned density peak (bins ``dr`` wide)."""
    r = np.asarray(r, dtype=float)
    r_max = float(r.max()) if r_max is None else r_max
    nb = max(int(math.ceil(r_max / dr)), 2)
    centres, count, mean, _ = binned(r, rho, np.arange(nb + 1) * dr)
    return peak_position(centres, mean)


# ------------------------------------------------------------------ detectors

def sphericity(pos, rho, centre, box, dim=None, n_directions=None, rho_ambient=None,
               dr=None, threshold: float = 0.05) -> Detection:
    """Spread of a blast's shock radius over directions: std/mean of per-cone radii.

    Particles are split into direction cones around ``centre`` (``n_directions``
    angular sectors in 2D, default 16; Fibonacci cells on the sphere in 3D, default
    24); in each cone the shock radius is the outer crossing of the binned density
    through half its peak above ``rho_ambient`` (default: the median density). One
    clean blast gives a spread of a few 1e-3..1e-2; several blasts started at
    different particles (thesis fig. 4.2) give tens of per cent. Bins are ``dr`` wide
    (default: the mean interparticle spacing). Fails above ``threshold`` or when a
    cone has no measurable shock.
    """
    pos = np.asarray(pos, dtype=float)
    rho = np.asarray(rho, dtype=float)
    dim = used_dimensions(pos, dim)
    if dim < 2:
        raise ValueError("sphericity needs a 2D or 3D blast")
    n = n_directions or (16 if dim == 2 else 24)
    d = min_image(pos[:, :dim] - np.asarray(centre, dtype=float)[:dim], box)
    r = np.sqrt(np.sum(d * d, axis=1))
    volume = float(np.prod([b for b in box[:dim]]))
    spacing = (volume / len(pos)) ** (1.0 / dim)
    dr = dr or spacing
    rho_ambient = float(np.median(rho)) if rho_ambient is None else float(rho_ambient)
    cone = direction_cones(d, dim, n)
    # The cone edge reaches at most half the shortest box side: beyond, images overlap.
    r_max = 0.5 * min(box[:dim])
    radii = np.full(n, math.nan)
    for k in range(n):  # a loop over a few tens of cones; each is vectorised
        sel = cone == k
        if np.count_nonzero(sel) >= 2:
            radii[k] = radial_shock_radius(r[sel], rho[sel], dr, rho_ambient, r_max)[0]
    measured = np.isfinite(radii)
    if not np.any(measured):
        return Detection("sphericity", math.nan, threshold, False,
                         {"n_directions": n, "radii": radii.tolist(), "reason": "no shock found"})
    mean = float(np.mean(radii[measured]))
    value = float(np.std(radii[measured]) / mean) if mean > 0 else math.inf
    passed = bool(value <= threshold and np.all(measured))
    return Detection("sphericity", value, threshold, passed,
                     {"n_directions": n, "mean_radius": mean, "radii": radii.tolist(),
                      "unmeasured": int(np.count_nonzero(~measured))})


def pairing(pos, box, dim=None, fball=None, spacing=None, fraction: float = 0.4,
            threshold: float = 0.02) -> Detection:
    """Fraction of particles whose nearest neighbour is closer than ``fraction`` x the spacing.

    ``spacing`` is the local mean interparticle spacing, per particle or scalar (for
    varying density pass (m/rho)^(1/dim)); default the global one (V/N)^(1/dim). A
    glass or lattice has next to none (nearest neighbours sit near one spacing); the
    pairing instability puts particles in pairs far closer (a Poisson set has ~23%
    below 0.4 in 3D). ``fball`` (support radius 2h, scalar or per particle) adds the
    median nearest-neighbour distance in units of h to the details. Fails above
    ``threshold``.
    """
    pos = np.asarray(pos, dtype=float)
    dim = used_dimensions(pos, dim)
    box = [float(b) for b in box[:dim]]
    x = pos[:, :dim].copy()
    periodic = all(b > 0 for b in box)
    if periodic:
        x = np.mod(x + 0.5 * np.asarray(box), box)
        # cKDTree wants coordinates strictly inside [0, L).
        x = np.where(x >= box, x - np.asarray(box), x)
    # Sliding-midpoint splits: the same exact nearest neighbours, the tree built 2-4x
    # faster than with median splits (a 128^3 blast snapshot: 0.8 s against 2.1 s),
    # queried as fast within the noise.
    tree = cKDTree(x, boxsize=box if periodic else None, balanced_tree=False, compact_nodes=False)
    dist, _ = tree.query(x, k=2, workers=thread_ceiling())  # as many threads as an engine would take
    nn = dist[:, 1]
    if spacing is None:
        spacing = (float(np.prod(box)) / len(x)) ** (1.0 / dim)
    ratio = nn / np.asarray(spacing, dtype=float)
    value = float(np.mean(ratio < fraction))
    details = {"median_nn_over_spacing": float(np.median(ratio)), "fraction": fraction}
    if fball is not None:
        details["median_nn_over_h"] = float(np.median(nn / (0.5 * np.asarray(fball, dtype=float))))
    return Detection("pairing", value, threshold, value <= threshold, details)


def velocity_noise(x, v, window, expected_v, c=None, threshold: float = 0.05) -> Detection:
    """RMS deviation of the flow from ``expected_v`` within ``window`` = (lo, hi) in x, over ``c``.

    ``v`` is (N,) or (N, d): then ``expected_v`` (scalar or per particle) applies to
    the first component and the transverse components count as noise too. ``c`` is
    the sound speed that sets the scale (default |expected_v|). A clean post-shock
    plateau has a scatter of about 1% of c; the bGasOnTheFlyPrediction +
    bGasConsistentPrediction mix-up of the thesis (fig. 4.1) gives far more.
    """
    x = np.asarray(x, dtype=float)
    v = np.asarray(v, dtype=float)
    if v.ndim == 1:
        v = v[:, None]
    sel = (x >= window[0]) & (x < window[1])
    if not np.any(sel):
        return Detection("velocity_noise", math.nan, threshold, False,
                         {"n": 0, "reason": "no particle in the window"})
    expected = np.broadcast_to(np.asarray(expected_v, dtype=float), x.shape)[sel]
    dv = v[sel].copy()
    dv[:, 0] -= expected
    rms = float(np.sqrt(np.mean(np.sum(dv * dv, axis=1))))
    scale = float(c) if c is not None else float(np.mean(np.abs(expected)))
    value = rms / scale if scale > 0 else math.inf
    return Detection("velocity_noise", value, threshold, value <= threshold,
                     {"n": int(np.count_nonzero(sel)), "rms": rms, "scale": scale})


def shock_width(x, rho, h, rho_pre=None, rho_post=None, plateau_length: float = 4.0,
                plateau_tol: float = 0.05, threshold: float = 6.0) -> Detection:
    """Width of a right-moving shock in units of the smoothing length ``h``, and whether it reached its plateau.

    The width is the distance between the outermost 10% and 90% crossings of the
    binned density (bins h/2) from ``rho_pre`` (default: the median of the rightmost
    tenth of the profile) to ``rho_post`` (default: the highest running median over
    ``plateau_length`` h behind the steepest drop). "Plateau reached" means the density over
    ``plateau_length`` h behind the 90% crossing stays within ``plateau_tol`` of
    rho_post: a shock only a few h old has not formed one yet (thesis fig. 4.4).
    Fails when wider than ``threshold`` h or without a plateau.
    """
    x = np.asarray(x, dtype=float)
    rho = np.asarray(rho, dtype=float)
    lo, hi = float(x.min()), float(x.max())
    nb = max(int(math.ceil((hi - lo) / (0.5 * h))), 4)
    edges = lo + (hi - lo) * np.arange(nb + 1) / nb
    edges[-1] = np.nextafter(hi, math.inf)
    centres, count, mean, _ = binned(x, rho, edges)
    ok = count > 0
    xc, q = centres[ok], mean[ok]
    if rho_pre is None:
        rho_pre = float(np.median(q[xc >= hi - 0.1 * (hi - lo)]))
    if rho_post is None:
        # The highest running median (over plateau_length h) behind the steepest drop:
        # the plateau level, ignoring a narrow post-shock overshoot.
        steep = xc[np.argmin(np.diff(q)) + 1] if len(q) > 1 else xc[0]
        behind = q[xc < steep]
        k = max(int(round(plateau_length * h / (0.5 * h))), 1)
        if len(behind) >= k:
            windows = np.lib.stride_tricks.sliding_window_view(behind, k)
            rho_post = float(np.max(np.median(windows, axis=1)))
        else:
            rho_post = float(q.max())
    jump = rho_post - rho_pre
    x10 = outer_crossing(xc, q, rho_pre + 0.1 * jump)
    pos, direction = level_crossings(xc, q, rho_pre + 0.9 * jump)
    pos = pos[(direction < 0) & (pos <= x10)] if math.isfinite(x10) else np.empty(0)
    x90 = float(pos.max()) if len(pos) else math.nan
    width = (x10 - x90) / h if math.isfinite(x10) and math.isfinite(x90) else math.nan
    plateau = False
    if math.isfinite(x90):
        behind = (xc <= x90) & (xc >= x90 - plateau_length * h)
        span = xc[behind]
        covered = len(span) > 0 and (x90 - span.min()) >= 0.75 * plateau_length * h
        plateau = bool(covered and np.all(np.abs(q[behind] / rho_post - 1.0) <= plateau_tol))
    passed = bool(math.isfinite(width) and width <= threshold and plateau)
    return Detection("shock_width", width, threshold, passed,
                     {"plateau_reached": plateau, "x10": x10, "x90": x90,
                      "rho_pre": rho_pre, "rho_post": rho_post})


def escaped_particles(pos_before, pos_after, box, max_fraction: float = 0.25) -> Detection:
    """Particles that left the box or jumped across it between two outputs.

    Counts particles whose new position is not finite or outside [-L/2, L/2) on a
    periodic axis, and those whose minimum-image displacement exceeds
    ``max_fraction`` of the box side (a jump of more than half a box cannot be told
    from a periodic wrap, so a quarter box already counts). The thesis's broken
    time step moved particles further than the box side in one step (§4.2.3).
    Passes only with none.
    """
    a = np.asarray(pos_before, dtype=float)
    b = np.asarray(pos_after, dtype=float)
    if a.shape != b.shape:
        raise ValueError(f"positions before {a.shape} and after {b.shape} differ in shape")
    dims = min(a.shape[1], len(box))
    lengths = np.array([float(v) for v in box[:dims]])
    periodic = lengths > 0
    finite = np.all(np.isfinite(b), axis=1)
    half = 0.5 * np.where(periodic, lengths, np.inf)
    with np.errstate(invalid="ignore"):
        outside = np.any((b[:, :dims] < -half) | (b[:, :dims] >= half), axis=1) | ~finite
        d = min_image(b[:, :dims] - a[:, :dims], list(lengths))
        jumped = np.any(np.abs(d) > max_fraction * np.where(periodic, lengths, np.inf), axis=1)
    bad = outside | jumped
    count = int(np.count_nonzero(bad))
    return Detection("escaped_particles", float(count), 0.0, count == 0,
                     {"outside": int(np.count_nonzero(outside)), "jumped": int(np.count_nonzero(jumped & ~outside)),
                      "first": np.nonzero(bad)[0][:10].tolist()})


def _total(record) -> float:
    if isinstance(record, dict):
        return float(record["total"])
    if hasattr(record, "total"):
        return float(record.total)
    return float(record)


def energy_drift(records, threshold: float = 5e-3) -> Detection:
    """Largest relative change of the total energy over a run: max |E - E_0| / |E_0|.

    ``records`` are StepRecords, dicts with ``"total"`` (a ``.steps.jsonl`` line) or
    plain numbers, in time order; the first is the reference. Fails above ``threshold``.
    """
    totals = np.array([_total(r) for r in records], dtype=float)
    if len(totals) == 0:
        return Detection("energy_drift", math.nan, threshold, False, {"reason": "no records"})
    e0 = totals[0]
    scale = abs(e0) if e0 != 0 else float(np.max(np.abs(totals))) or 1.0
    change = np.abs(totals - e0) / scale
    value = float(np.max(change)) if np.all(np.isfinite(change)) else math.inf
    return Detection("energy_drift", value, threshold, value <= threshold,
                     {"records": len(totals), "final": float(change[-1]), "worst_index": int(np.argmax(change))})


def bad_fields(snapshot) -> Detection:
    """Gas particles with a non-finite field, negative density or temperature, or non-positive mass.

    A zero density (an IC written before any density pass) is counted in the
    details (``rho_zero``) but is not bad. Passes only with none.
    """
    gas = snapshot.gas
    nonfinite = np.zeros(len(gas), dtype=bool)
    per_field = {}
    for name in gas.dtype.names:
        col = np.asarray(gas[name], dtype=float)
        bad = ~np.isfinite(col)
        if np.any(bad):
            per_field[name] = int(np.count_nonzero(bad))
        nonfinite |= bad
    with np.errstate(invalid="ignore"):
        neg_rho = np.asarray(gas["rho"]) < 0
        neg_temp = np.asarray(gas["temp"]) < 0
        bad_mass = ~(np.asarray(gas["mass"]) > 0)
    bad = nonfinite | neg_rho | neg_temp | bad_mass
    count = int(np.count_nonzero(bad))
    return Detection("bad_fields", float(count), 0.0, count == 0,
                     {"nonfinite": per_field, "negative_rho": int(np.count_nonzero(neg_rho)),
                      "negative_temp": int(np.count_nonzero(neg_temp)),
                      "bad_mass": int(np.count_nonzero(bad_mass)),
                      "rho_zero": int(np.count_nonzero(np.asarray(gas["rho"]) == 0)),
                      "first": np.nonzero(bad)[0][:10].tolist()})
