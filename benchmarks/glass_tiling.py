"""Tiled glasses against a whole-volume relaxation of the same size, and the thesis's glass.

The thesis-sized ICs (`sphtest suite thesis`) tile a 16^3 glass made with the
recommended recipe (`problems.presets.THESIS_GLASS`). This relaxes a W^3 glass as
one piece with the same recipe, tiles T^3 glasses (W/T copies a side) into the same
box, and measures all of them, and the thesis's own relaxed glass (128x16x16,
pkdgrav3, 1600 steps), with the figures `sphtest relax` reports: density and
pressure noise with the cubic spline at nSmooth 32, RMS velocity (over the sound
speed), the structure factor at the start grid's wave vectors; plus the density
scatter within a spacing of the tiles' faces against the rest (the seams).

    PYTHONPATH=python python benchmarks/glass_tiling.py [--whole 32] [--tile 16] [--seeds 0 1 2]

Glasses are cached (the sphtest glass cache, or --cache), so a rerun only measures.
Writes benchmarks/results/glass_tiling.json and prints a markdown table.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
try:  # an installed sphtest wins; else this checkout's (engine built in place)
    import sphtest  # noqa: F401
except ImportError:
    sys.path.insert(0, str(ROOT / "python"))

from sphtest.glass import make as G  # noqa: E402
from sphtest.glass.quality import measure_density, quality, seam_noise  # noqa: E402
from sphtest.io import atomic, tipsy  # noqa: E402
from sphtest.io.jsonsafe import plain  # noqa: E402
from sphtest.io.units import Units  # noqa: E402

THESIS_GLASS = ROOT / "tests" / "data" / "thesis" / "sod_ic_grid_isentrope_right_relaxed1600.tipsy"
THESIS_BOX = (1.0, 0.125, 0.125)
SPACING = 1.0 / 128              # the thesis's 128^3 blast (and the tube's low-density side)
FIGURES = ("density_noise", "max_density_dev", "pressure_noise", "vrms_over_c", "s_lattice_max",
           "s_lattice_mean", "grid_survival")


def timed_glass(cache, side, seed, gamma, threads):
    """The cached glass of side^3 particles at the thesis spacing, and the seconds it took (0: cached)."""
    start = time.perf_counter()
    glass = G.cached_glass(cache_dir=cache, shape=(side,) * 3, box=(side * SPACING,) * 3, dim=3, seed=seed,
                           gamma=gamma, start="perturbed", threads=threads)
    return glass, time.perf_counter() - start


def seams(pos, box, reps, spacing, threads):
    rho = measure_density(pos, box, 3, threads=threads)
    seam, interior = seam_noise(pos, rho, box, reps, width=spacing)
    return {"seam_rms": seam, "interior_rms": interior, "seam_over_interior": seam / interior}


def whole_row(cache, side, seed, gamma, threads):
    glass, seconds = timed_glass(cache, side, seed, gamma, threads)
    # The whole glass's own periodic faces, cut as the tiles' would be: the reference scatter.
    reps = (2, 2, 2)
    return {"kind": "whole", "side": side, "seed": seed, "n": glass.n, "relax_seconds": seconds,
            **{k: glass.quality.get(k) for k in FIGURES},
            **seams(glass.pos, glass.box, reps, glass.spacing, threads)}


def tiled_row(cache, side, tile_side, seed, gamma, threads):
    base, seconds = timed_glass(cache, tile_side, seed, gamma, threads)
    reps = (side // tile_side,) * 3
    tiled = G.tile(base, reps)
    c0 = G.sound_speed(base.recipe["u0"], gamma)
    # Velocities tile exactly, so the copies' RMS speed is the base's.
    q = quality(tiled.pos, tiled.box, 3, temperature=tiled.u_rel, grid_shape=(side,) * 3, threads=threads)
    q["vrms_over_c"] = base.quality["vrms"] / c0
    return {"kind": f"tiled {tile_side}^3 x {reps[0]}^3", "side": side, "seed": seed, "n": tiled.n,
            "relax_seconds": seconds, **{k: q.get(k) for k in FIGURES},
            **seams(tiled.pos, tiled.box, reps, tiled.spacing, threads)}


def thesis_row(threads):
    snap = tipsy.read(THESIS_GLASS)
    c0 = G.sound_speed(float(Units(*G.THESIS_UNITS).u_from_T(G.THESIS_TEMPERATURE, 1.4)), 1.4)
    q = quality(snap.gas_pos(), THESIS_BOX, 3, temperature=snap.gas["temp"], vel=snap.gas_vel(), sound_speed=c0,
                threads=threads)
    return {"kind": "thesis (pkdgrav3, 1600 steps)", "side": None, "seed": None, "n": q["n"],
            "relax_seconds": None, **{k: q.get(k) for k in FIGURES}}


def table(rows) -> str:
    head = ("glass", "N", "seed", "relax s", "density %", "max drho %", "pressure %", "vrms/c", "S max",
            "S mean", "grid survival", "seam/interior")
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [r["kind"], str(r["n"]), "" if r["seed"] is None else str(r["seed"]),
                 "" if not r["relax_seconds"] else f"{r['relax_seconds']:.0f}",
                 f"{100 * r['density_noise']:.3f}", f"{100 * r['max_density_dev']:.2f}",
                 f"{100 * r['pressure_noise']:.3f}", f"{r['vrms_over_c']:.2g}", f"{r['s_lattice_max']:.3g}",
                 f"{r['s_lattice_mean']:.3g}", f"{r['grid_survival']:.3g}",
                 f"{r['seam_over_interior']:.3f}" if "seam_over_interior" in r else ""]
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def ratios(rows) -> dict:
    """Per figure, the tiled glasses' mean over the whole glasses' mean (1: the same; < 1: better)."""
    whole = [r for r in rows if r["kind"] == "whole"]
    tiled = [r for r in rows if r["kind"].startswith("tiled")]
    return {k: float(np.mean([r[k] for r in tiled]) / np.mean([r[k] for r in whole])) for k in FIGURES}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--whole", type=int, default=32, help="side of the whole-volume glass (particles)")
    ap.add_argument("--tile", type=int, default=16, help="side of the tiled glass")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0], help="start seeds of the whole glasses")
    ap.add_argument("--tile-seeds", type=int, nargs="+", default=[0, 1, 2], help="start seeds of the tiles")
    ap.add_argument("--gamma", type=float, default=5 / 3, help="the blast's 5/3 (the tube's is 1.4)")
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--cache", default=None, help="glass cache [default: $SPHTEST_CACHE or ~/.cache/sphtest/glasses]")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "glass_tiling.json"))
    args = ap.parse_args()
    if args.whole % args.tile:
        ap.error(f"--whole {args.whole} is not a multiple of --tile {args.tile}")

    rows = [thesis_row(args.threads)]
    for seed in args.seeds:
        rows.append(whole_row(args.cache, args.whole, seed, args.gamma, args.threads))
    for seed in args.tile_seeds:
        rows.append(tiled_row(args.cache, args.whole, args.tile, seed, args.gamma, args.threads))
    result = {"whole": args.whole, "tile": args.tile, "gamma": args.gamma, "load_average": os.getloadavg(),
              "rows": rows, "tiled_over_whole": ratios(rows)}
    atomic.write_text(Path(args.out), json.dumps(plain(result), indent=2) + "\n")
    print(table(rows))
    print("\ntiled / whole (means): " + ", ".join(f"{k} {v:.3f}" for k, v in result["tiled_over_whole"].items()))


if __name__ == "__main__":
    main()
