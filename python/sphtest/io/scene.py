"""The IC sidecar: ``<prefix>.json`` beside every IC that ``sphtest ic`` writes.

It says which scene an IC is, so ``sphtest compare`` knows the exact solution that
applies. Format (version 1; all quantities in code units unless the key says so)::

    {"sphtest_scene": 1, "test": "sod" | "sedov", "dim": 1 | 2 | 3, "gamma": 1.4,
     "box": [Lx, Ly, Lz], "t0": 0.0, "n_particles": N,
     "units": Units.as_dict(), "mean_molecular_weight": 1.0,
     # sod: the states of the left (x < interfaces[0]) and right gas, the left|right
     # interface and the periodic right|left one half a tube further, and the code
     # time after t0 when the waves of the two interfaces meet
     "left": {"rho", "P", "v", "T_K", "rho_kgm3", "P_Pa"}, "right": {...},
     "interfaces": [x0, x0 + Lx/2], "valid_until": t,
     # sedov: ambient density, blast energy (code and J), where and how it was put in
     "rho0", "energy", "energy_J", "centre": [x, y, z], "inject": "ball" | "particle",
     "n_injected": k, "radius": r,
     # optional, any test
     "glass": {...recipe...}, "resolution": ..., "preset": "sedov-3d",
     # optional, sedov: the ambient gas's specific internal energy (code) and temperature
     "u0": .., "T0_K": ..,
     # optional, any test: the neighbour number of the IC's density pass (the Tipsy
     # file's rho and hsmooth, and the isentrope temperatures), the .par's nSmooth as
     # written; a run with another nSmooth (--set) recomputes rho and hsmooth at its start
     "n_smooth": 32}

Keys not listed are kept and ignored, so newer writers stay readable.
"""
from __future__ import annotations

import json
import math
import re
from pathlib import Path

from .. import problems
from .atomic import write_text
from .files import read_text
from ..errors import UserError
from .units import Units

SCENE_VERSION = 1
SIDECAR_SUFFIX = ".json"

# pkdgrav3 names outputs "<achOutName>.<step:05d>"; the run name is what precedes the step.
_STEP_SUFFIX = re.compile(r"^(?P<run>.+)\.(?P<step>\d+)$")
# SWIFT and Gadget name them "<basename>_<index>.hdf5" (a split one "<basename>_<index>.<part>.hdf5").
_HDF5_SUFFIX = re.compile(r"^(?P<run>.+)_(?P<step>\d+)(\.\d+)?\.hdf5$")
# A snapshot time may sit this far (relative to the scale of t) before t0 (float32 rounding).
_TIME_SLACK = 1e-9


def fail(path, place: str, what: str, expected: str):
    """Raise the one-line error ``PATH: PLACE: WHAT; expected EXPECTED``."""
    raise UserError(f"{path}: {place}: {what}; expected {expected}")


def is_number(value) -> bool:
    """A finite int or float (not a bool)."""
    return (not isinstance(value, bool)) and isinstance(value, (int, float)) and math.isfinite(value)


def number(path, data: dict, key: str, where: str = "", positive: bool = False,
            minimum: float | None = None):
    place = f"{where}{key}"
    if key not in data:
        fail(path, place, "missing", "a number")
    value = data[key]
    if not is_number(value):
        fail(path, place, f"{value!r} is not a finite number", "a number")
    if positive and not value > 0:
        fail(path, place, f"{value!r} is not positive", "a number > 0")
    if minimum is not None and value < minimum:
        fail(path, place, f"{value!r} is below {minimum}", f"a number >= {minimum}")
    return float(value)


def integer(path, data: dict, key: str, choices=None, minimum: int | None = None) -> int:
    """``data[key]`` as an int, refused unless present (and among ``choices`` / >= minimum if asked)."""
    if key not in data:
        fail(path, key, "missing", "an integer")
    value = data[key]
    if isinstance(value, bool) or not isinstance(value, int):
        fail(path, key, f"{value!r} is not an integer", "an integer")
    if choices is not None and value not in choices:
        fail(path, key, f"{value!r} is not allowed", "one of " + ", ".join(map(str, choices)))
    if minimum is not None and value < minimum:
        fail(path, key, f"{value!r} is below {minimum}", f"an integer >= {minimum}")
    return value


def vector(path, data: dict, key: str, length: int = 3):
    """``data[key]`` as a list of ``length`` finite floats."""
    value = data.get(key)
    if key not in data:
        fail(path, key, "missing", f"a list of {length} numbers")
    if not isinstance(value, list) or len(value) != length or not all(is_number(v) for v in value):
        fail(path, key, f"{value!r} is not a list of {length} finite numbers", f"a list of {length} numbers")
    return [float(v) for v in value]


def _check_units(path, data: dict) -> None:
    units = data.get("units")
    if not isinstance(units, dict):
        fail(path, "units", f"{units!r} is not an object", "Units.as_dict() (kpc_unit, msol_unit, gas_const)")
    for key in ("kpc_unit", "msol_unit"):
        if key not in units:
            fail(path, f"units.{key}", "missing", "a number, or null for dimensionless units")
        value = units[key]
        if value is not None and not (is_number(value) and value > 0):
            fail(path, f"units.{key}", f"{value!r} is not a positive number", "a number > 0 or null")
    if (units["kpc_unit"] is None) != (units["msol_unit"] is None):
        fail(path, "units", "kpc_unit and msol_unit: only one is null", "both numbers or both null")
    if units["kpc_unit"] is None:
        number(path, units, "gas_const", "units.", positive=True)


def validate_scene(scene, path="<scene>") -> dict:
    """Check a scene dict's keys and types; raise a one-line UserError naming ``path`` and the key.

    Returns the dict unchanged (so ``load_scene`` and ``write_scene`` share one check).
    """
    if not isinstance(scene, dict):
        fail(path, "top level", f"a {type(scene).__name__}", "a JSON object (a sphtest IC sidecar)")
    if "sphtest_scene" not in scene:
        fail(path, "sphtest_scene", "missing", f"{SCENE_VERSION} (this is not a sphtest IC sidecar)")
    integer(path, scene, "sphtest_scene", choices=(SCENE_VERSION,))
    test = scene.get("test")
    if test not in problems.names():
        fail(path, "test", f"{test!r}", "one of " + ", ".join(repr(t) for t in problems.names()))
    dim = integer(path, scene, "dim", choices=(1, 2, 3))
    gamma = number(path, scene, "gamma")
    if not gamma > 1:
        fail(path, "gamma", f"{gamma!r} is not above 1", "an adiabatic index > 1")
    box = vector(path, scene, "box")
    for axis in range(dim):
        if not box[axis] > 0:
            fail(path, "box", f"length {box[axis]!r} along axis {'xyz'[axis]} of a {dim}D scene",
                  "positive lengths in the used dimensions")
    if any(v < 0 for v in box):
        fail(path, "box", f"{box!r} has a negative length", "lengths >= 0")
    number(path, scene, "t0")
    integer(path, scene, "n_particles", minimum=1)
    _check_units(path, scene)
    number(path, scene, "mean_molecular_weight", positive=True)
    for key, kind in (("preset", str), ("glass", dict)):
        if key in scene and not isinstance(scene[key], kind):
            fail(path, key, f"{scene[key]!r}", f"a {'string' if kind is str else 'JSON object'}")

    problems.get(test).check_scene(path, scene)
    return scene


def load_scene(path) -> dict:
    """Read and validate a sidecar; returns the scene dict (with ``"sidecar"`` set to the path)."""
    path = Path(path)
    text = read_text(path, "an IC sidecar <prefix>.json")
    try:
        scene = json.loads(text)
    except json.JSONDecodeError as err:
        raise UserError(f"{path}:{err.lineno}: invalid JSON ({err.msg}); expected a sphtest IC sidecar") from None
    validate_scene(scene, path)
    scene = dict(scene)
    scene["sidecar"] = str(path)
    return scene


def write_scene(path, scene: dict) -> None:
    """Validate ``scene`` and write it atomically as ``path`` (pretty JSON)."""
    validate_scene(scene, path)
    data = {k: v for k, v in scene.items() if k != "sidecar"}
    write_text(path, json.dumps(data, indent=2, sort_keys=False) + "\n")


def scene_units(scene: dict) -> Units:
    """The scene's code units."""
    return Units.from_dict(scene["units"])


def scene_for_snapshot(snapshot, scene: dict, path) -> dict:
    """Check that ``snapshot`` (a tipsy.Snapshot read from ``path``) belongs to ``scene``.

    Refuses, with one line naming ``path``, a different gas particle count or a header
    time before the scene's t0. Returns a copy of the scene with ``"elapsed"`` (code
    time since t0) and ``"snapshot"`` (the path) added.
    """
    expected = scene["n_particles"]
    where = scene.get("sidecar", "the IC sidecar")
    if snapshot.n_gas != expected:
        raise UserError(f"{path}: gas particles: {snapshot.n_gas} but {where} says {expected}; "
                        "expected a snapshot of the run started from that IC")
    t0 = float(scene["t0"])
    elapsed = float(snapshot.time) - t0
    if elapsed < -_TIME_SLACK * max(1.0, abs(t0)):
        raise UserError(f"{path}: header time {snapshot.time:.9g} is before the scene's start t0 = {t0:.9g} "
                        f"({where}); expected a snapshot taken at or after t0")
    out = dict(scene)
    out["elapsed"] = max(elapsed, 0.0)
    out["snapshot"] = str(path)
    return out


def run_name(snapshot_path) -> str:
    """The run a snapshot belongs to: ``sod.00010`` and ``sod_0001.hdf5`` -> ``sod``; ``sod_ic.tipsy`` -> ``sod_ic``."""
    name = Path(snapshot_path).name
    match = _STEP_SUFFIX.match(name) or _HDF5_SUFFIX.match(name)
    if match:
        return match["run"]
    return Path(name).stem if "." in name else name


def _is_sidecar(path: Path) -> bool:
    try:
        data = json.loads(read_text(path, "an IC sidecar"))
    except (UserError, json.JSONDecodeError):
        return False
    return isinstance(data, dict) and "sphtest_scene" in data


def find_sidecar(snapshot_path) -> Path:
    """The sidecar of a snapshot's run: ``<run>.json`` beside it, else the only sidecar in its folder.

    Raises a UserError (suggesting ``--ic``) when there is none or several to choose from.
    """
    snapshot_path = Path(snapshot_path)
    folder = snapshot_path.parent
    named = folder / (run_name(snapshot_path) + SIDECAR_SUFFIX)
    if named.is_file():
        return named
    candidates = sorted(p for p in folder.glob("*" + SIDECAR_SUFFIX) if p.is_file() and _is_sidecar(p))
    if len(candidates) == 1:
        return candidates[0]
    if not candidates:
        raise UserError(f"{snapshot_path}: no IC sidecar found ({named.name} or a *.json with "
                        f"\"sphtest_scene\" in {folder}); expected one, or name it with --ic")
    names = ", ".join(p.name for p in candidates)
    raise UserError(f"{snapshot_path}: several IC sidecars in {folder} ({names}) and none named "
                    f"{named.name}; expected one, or choose with --ic")
