"""SWIFT and Gadget-style HDF5 snapshots: IC writer and snapshot reader.

Both are "Gadget HDF5": a ``Header`` group (BoxSize, Time, NumPart_ThisFile,
NumPart_Total, NumPart_Total_HighWord, MassTable, Flag_Entropy_ICs,
NumFilesPerSnapshot) and one group per particle type, gas being ``PartType0``
(Coordinates, Velocities, Masses, ParticleIDs, InternalEnergy, SmoothingLength,
Density). They differ where it matters here:

- **SWIFT** (``Header/Code`` = "SWIFT", or a ``Units`` group with its "Unit length
  in cgs (U_L)" attributes): snapshots spell fields in the plural
  (``InternalEnergies``, ``SmoothingLengths``, ``Densities``); its smoothing length
  h is the kernel's support over ``kernel_gamma`` (1.825742 for the 3D cubic
  spline), so sphtest's fBall = kernel_gamma h. Units: the ``Units`` group.
- **Gadget** (Gadget-2/3/4, GIZMO, AREPO): ``SmoothingLength`` is the support
  itself (AREPO has none). Units: ``UnitLength_in_cm``, ``UnitMass_in_g``,
  ``UnitVelocity_in_cm_per_s`` in the ``Parameters`` or ``Header`` group; a file
  without them is taken to be in the scene's code units.

Both put the box at [0, L); sphtest's is [-L/2, L/2): the reader and writer shift.
A snapshot read here becomes a :class:`sphtest.io.tipsy.Snapshot` in sphtest's
code units (those of the scene's sidecar) with Tipsy's meanings: ``temp`` in K from
u with the scene's gas constant, gamma and mean molecular weight, ``hsmooth`` =
fBall/2, particles sorted by ParticleIDs (the IC's order when the IDs are 1..N).

h5py is an optional dependency (``pip install 'sphtest[hdf5]'``).
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from . import tipsy
from .atomic import atomic_path
from .units import Units
from ..errors import UserError

HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
FLAVOURS = ("swift", "gadget")
N_TYPES = 6  # Gadget's particle types; SWIFT reads the same six-entry header arrays

# SWIFT's ``Units`` attributes (its own spelling, src/common_io.c).
SWIFT_UNITS = {"mass": "Unit mass in cgs (U_M)", "length": "Unit length in cgs (U_L)",
               "time": "Unit time in cgs (U_t)", "current": "Unit current in cgs (U_I)",
               "temperature": "Unit temperature in cgs (U_T)"}
GADGET_UNITS = {"length": "UnitLength_in_cm", "mass": "UnitMass_in_g", "velocity": "UnitVelocity_in_cm_per_s"}

# Field names as each flavour's snapshots spell them, IC spelling last.
_FIELDS = {
    "swift": {"u": ("InternalEnergies", "InternalEnergy"), "h": ("SmoothingLengths", "SmoothingLength"),
              "rho": ("Densities", "Density"), "phi": ("Potentials", "Potential")},
    "gadget": {"u": ("InternalEnergy",), "h": ("SmoothingLength", "SmoothingLengths"),
               "rho": ("Density", "Densities"), "phi": ("Potential",)},
}
_PART_FILE = re.compile(r"^(?P<base>.+)\.(?P<part>\d+)\.hdf5$")

# SWIFT's kernel_gamma (support H over its h) by kernel and dimension (src/kernel_hydro.h).
KERNEL_GAMMA = {
    "cubic-spline": {1: 1.732051, 2: 1.778002, 3: 1.825742},
    "quartic-spline": {1: 1.936492, 2: 1.977173, 3: 2.018932},
    "quintic-spline": {1: 2.121321, 2: 2.158131, 3: 2.195775},
    "wendland-C2": {1: 1.620185, 2: 1.897367, 3: 1.936492},
    "wendland-C4": {2: 2.171239, 3: 2.207940},
    "wendland-C6": {2: 2.415230, 3: 2.449490},
}


def h5py_module(path=None):
    """h5py, or a one-line error naming the extra that installs it."""
    try:
        import h5py
    except ImportError:
        where = f"{path}: " if path is not None else ""
        raise UserError(f"{where}HDF5 snapshots need h5py, which is not installed; "
                        "expected it from pip install 'sphtest[hdf5]'") from None
    return h5py


def is_hdf5(path) -> bool:
    """True if the file starts with the HDF5 signature (at 0 or a user block of 512, 1024, ... bytes)."""
    try:
        with open(path, "rb") as fh:
            offset = 0
            while True:
                fh.seek(offset)
                head = fh.read(8)
                if head == HDF5_SIGNATURE:
                    return True
                if len(head) < 8 or offset >= 1 << 20:
                    return False
                offset = 512 if offset == 0 else 2 * offset
    except OSError:
        return False


def flavour_of(handle) -> str | None:
    """"swift", "gadget" or None (not a Gadget-style snapshot) for an open h5py file."""
    header = handle.get("Header")
    if header is None or "PartType0" not in handle:
        return None
    code = header.attrs.get("Code")
    if code is None and "Code" in handle:
        code = handle["Code"].attrs.get("Code")
    if isinstance(code, bytes):
        code = code.decode(errors="replace")
    if code is not None and str(code).strip().upper() == "SWIFT":
        return "swift"
    units = handle.get("Units")
    if units is not None and SWIFT_UNITS["length"] in units.attrs:
        return "swift"
    return "gadget"


# ---------------------------------------------------------------- units

def scene_cgs(units: Units) -> dict:
    """One sphtest code unit of length, mass and time in cgs (1 cm, 1 g, 1 s for dimensionless units)."""
    if units.is_dimensionless:
        return {"length": 1.0, "mass": 1.0, "time": 1.0}
    return {"length": units.length_m * 100.0, "mass": units.mass_kg * 1000.0, "time": units.time_s}


def _attr_number(group, name):
    if group is None or name not in group.attrs:
        return None
    value = np.asarray(group.attrs[name]).ravel()
    if value.size != 1 or not np.isfinite(value[0]) or not value[0] > 0:
        return None
    return float(value[0])


def file_cgs(handle, flavour: str) -> dict | None:
    """The file's unit of length, mass and time in cgs, or None when it does not say."""
    if flavour == "swift":
        group = handle.get("Units")
        values = {k: _attr_number(group, SWIFT_UNITS[k]) for k in ("length", "mass", "time")}
        return values if all(values.values()) else None
    for group_name in ("Parameters", "Header", "Units"):
        group = handle.get(group_name)
        found = {k: _attr_number(group, n) for k, n in GADGET_UNITS.items()}
        if not all(found.values()):  # GIZMO spells them UnitLength_In_CGS, ...
            alt = {"length": "UnitLength_In_CGS", "mass": "UnitMass_In_CGS", "velocity": "UnitVelocity_In_CGS"}
            found = {k: _attr_number(group, n) for k, n in alt.items()}
        if all(found.values()):
            return {"length": found["length"], "mass": found["mass"],
                    "time": found["length"] / found["velocity"]}
    return None


def _factors(file_units: dict | None, scene_units: dict) -> dict:
    """Multiply a file value by these to get sphtest code units."""
    if file_units is None:
        file_units = scene_units
    length = file_units["length"] / scene_units["length"]
    mass = file_units["mass"] / scene_units["mass"]
    time = file_units["time"] / scene_units["time"]
    velocity = length / time
    return {"length": length, "mass": mass, "time": time, "velocity": velocity,
            "specific_energy": velocity ** 2, "density": mass / length ** 3}


# ---------------------------------------------------------------- writing

def kernel_gamma(kernel: str, dim: int) -> float:
    """SWIFT's kernel_gamma of ``kernel`` (its configure name) in ``dim`` dimensions."""
    try:
        return KERNEL_GAMMA[kernel][dim]
    except KeyError:
        raise UserError(f"SWIFT kernel {kernel!r} in {dim}D: unknown; expected one of "
                        + ", ".join(f"{k} ({'/'.join(f'{d}D' for d in v)})" for k, v in KERNEL_GAMMA.items())) from None


def write_ic(path, snap: tipsy.Snapshot, scene: dict, flavour: str = "swift", kernel_gamma_value: float = 1.0,
             particle_ids=None) -> None:
    """Write ``snap``'s gas (sphtest's IC) as a SWIFT or Gadget HDF5 IC, atomically.

    Positions move from [-L/2, L/2) to [0, L) in the scene's dimensions (unused axes
    stay 0), u comes from Tipsy's temperature with the scene's gas constant, gamma and
    mean molecular weight, ``SmoothingLength`` is fBall / kernel_gamma (SWIFT) or
    fBall (Gadget: the support), IDs 1..N unless given. The ``Units`` group (SWIFT)
    holds the scene's code units in cgs, so the code's internal units are sphtest's.
    """
    if flavour not in FLAVOURS:
        raise ValueError(f"flavour must be one of {FLAVOURS}; got {flavour!r}")
    h5py = h5py_module(path)
    dim = int(scene["dim"])
    box = np.asarray(scene["box"], dtype=float)
    units = Units.from_dict(scene["units"])
    gamma, mu = float(scene["gamma"]), float(scene["mean_molecular_weight"])
    gas = snap.gas
    n = len(gas)
    pos = snap.gas_pos()
    pos[:, :dim] += 0.5 * box[:dim]
    pos[:, dim:] = 0.0
    fball = 2.0 * np.asarray(gas["hsmooth"], dtype=np.float64)
    h = fball / kernel_gamma_value if flavour == "swift" else fball
    u = units.u_from_T(np.asarray(gas["temp"], dtype=np.float64), gamma, mu)
    ids = np.arange(1, n + 1, dtype=np.uint64) if particle_ids is None else np.asarray(particle_ids, np.uint64)
    counts = np.zeros(N_TYPES, dtype=np.uint32)
    counts[0] = n & 0xFFFFFFFF
    high = np.zeros(N_TYPES, dtype=np.uint32)
    high[0] = n >> 32
    path = Path(path)
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as f:
            hdr = f.create_group("Header")
            # Unused axes get the longest used length (SWIFT sizes its cells by them).
            hdr.attrs["BoxSize"] = np.where(box > 0, box, box[:dim].max())
            hdr.attrs["Time"] = float(snap.time)
            hdr.attrs["NumPart_ThisFile"] = counts.astype(np.int64) + (high.astype(np.int64) << 32)
            hdr.attrs["NumPart_Total"] = counts
            hdr.attrs["NumPart_Total_HighWord"] = high
            hdr.attrs["MassTable"] = np.zeros(N_TYPES)
            hdr.attrs["Flag_Entropy_ICs"] = np.zeros(N_TYPES, dtype=np.int32)
            hdr.attrs["NumFilesPerSnapshot"] = np.int32(1)
            hdr.attrs["Dimension"] = np.int32(dim)
            if flavour == "swift":
                grp = f.create_group("Units")
                cgs = scene_cgs(units)
                for key in ("mass", "length", "time"):
                    grp.attrs[SWIFT_UNITS[key]] = cgs[key]
                grp.attrs[SWIFT_UNITS["current"]] = 1.0
                grp.attrs[SWIFT_UNITS["temperature"]] = 1.0
            part = f.create_group("PartType0")
            part.create_dataset("Coordinates", data=pos, dtype=np.float64)
            part.create_dataset("Velocities", data=snap.gas_vel(), dtype=np.float32)
            part.create_dataset("Masses", data=gas["mass"], dtype=np.float32)
            part.create_dataset("SmoothingLength", data=h, dtype=np.float32)
            part.create_dataset("InternalEnergy", data=u, dtype=np.float32)
            part.create_dataset("Density", data=gas["rho"], dtype=np.float32)
            part.create_dataset("ParticleIDs", data=ids, dtype=np.uint64)


# ---------------------------------------------------------------- reading

def _dataset(part, names, path, required=True, n=None):
    for name in names:
        if name in part:
            data = np.asarray(part[name])
            if n is not None and len(data) != n:
                raise UserError(f"{path}: PartType0/{name}: {len(data)} rows; expected {n} (NumPart_ThisFile)")
            return data
    if required:
        raise UserError(f"{path}: PartType0: no {' or '.join(names)}; expected a gas snapshot with that field")
    return None


def _part_files(path: Path, handle) -> list[Path]:
    """All files of a snapshot split over NumFilesPerSnapshot files (``base.0.hdf5``, ...)."""
    count = int(np.asarray(handle["Header"].attrs.get("NumFilesPerSnapshot", 1)).ravel()[0])
    if count <= 1:
        return [path]
    match = _PART_FILE.match(path.name)
    if not match:
        raise UserError(f"{path}: Header: NumFilesPerSnapshot = {count} but the name is not BASE.N.hdf5; "
                        "expected the parts named BASE.0.hdf5 ... BASE.{count - 1}.hdf5")
    files = [path.with_name(f"{match['base']}.{i}.hdf5") for i in range(count)]
    missing = [p.name for p in files if not p.is_file()]
    if missing:
        raise UserError(f"{path}: Header: NumFilesPerSnapshot = {count}; missing {missing[0]}; "
                        "expected every part beside the first")
    return files


def _gas_block(part, header, path, flavour):
    """Raw gas arrays of one file (file units): pos, vel, mass, u, h, rho, phi, ids."""
    n = int(np.asarray(header.attrs.get("NumPart_ThisFile", [0]))[0])
    pos = _dataset(part, ("Coordinates",), path, n=n).astype(np.float64).reshape(n, -1)
    vel = _dataset(part, ("Velocities",), path, n=n).astype(np.float64).reshape(n, -1)
    mass = _dataset(part, ("Masses",), path, required=False, n=n)
    if mass is None:
        table = np.asarray(header.attrs.get("MassTable", [0.0]), dtype=float)
        if not table[0] > 0:
            raise UserError(f"{path}: PartType0: no Masses and MassTable[0] = {table[0]}; "
                            "expected per-particle masses or a positive gas mass in the MassTable")
        mass = np.full(n, table[0])
    names = _FIELDS[flavour]
    ids = _dataset(part, ("ParticleIDs",), path, required=False, n=n)
    return {"pos": pos, "vel": vel, "mass": np.asarray(mass, dtype=np.float64),
            "u": _dataset(part, names["u"], path, n=n).astype(np.float64),
            "h": _optional(part, names["h"], path, n), "rho": _optional(part, names["rho"], path, n),
            "phi": _optional(part, names["phi"], path, n),
            "ids": None if ids is None else np.asarray(ids).astype(np.int64)}


def _optional(part, names, path, n):
    data = _dataset(part, names, path, required=False, n=n)
    return np.zeros(n) if data is None else data.astype(np.float64)


def read(path, scene: dict, kernel_gamma_value: float | None = None) -> tipsy.Snapshot:
    """Read a SWIFT or Gadget HDF5 snapshot into sphtest's snapshot object in the scene's code units.

    ``kernel_gamma_value``: SWIFT's support over h when the file does not say
    (``HydroScheme/Kernel gamma``); default the cubic spline's in the file's dimension.
    """
    h5py = h5py_module(path)
    path = Path(path)
    try:
        handle = h5py.File(path, "r")
    except OSError as err:
        raise UserError(f"{path}: cannot open as HDF5 ({err}); expected a SWIFT or Gadget snapshot") from None
    with handle:
        flavour = flavour_of(handle)
        if flavour is None:
            raise UserError(f"{path}: HDF5 without Header and PartType0 groups; expected a SWIFT or "
                            "Gadget-style snapshot")
        header = handle["Header"]
        factors = _factors(file_cgs(handle, flavour), scene_cgs(Units.from_dict(scene["units"])))
        file_dim = header.attrs.get("Dimension")
        time = float(np.asarray(header.attrs.get("Time", 0.0)).ravel()[0]) * factors["time"]
        box_attr = np.asarray(header.attrs.get("BoxSize", 0.0), dtype=float).ravel()
        shift = np.asarray(header.attrs.get("Shift", np.zeros(3)), dtype=float).ravel()
        scheme = handle.get("HydroScheme")
        if flavour == "swift" and scheme is not None and _attr_number(scheme, "Kernel gamma"):
            kernel_gamma_value = _attr_number(scheme, "Kernel gamma")  # the run's own, over any guess
        files = _part_files(path, handle)
    blocks = []
    for one in files:
        with h5py.File(one, "r") as f:
            if "PartType0" not in f:
                continue
            blocks.append(_gas_block(f["PartType0"], f["Header"], one, flavour))
    if not blocks:
        raise UserError(f"{path}: no PartType0 (gas) particles; expected an SPH snapshot")
    data = {k: np.concatenate([b[k] for b in blocks]) if blocks[0][k] is not None else None for k in blocks[0]}
    return _to_snapshot(data, scene, factors, time, box_attr, shift, flavour, file_dim, kernel_gamma_value, path)


def _lengths(values) -> str:
    return "[" + ", ".join(f"{v:.6g}" for v in values) + "]"


def _to_snapshot(data, scene, factors, time, box_attr, shift, flavour, file_dim, kgamma, path) -> tipsy.Snapshot:
    dim = int(scene["dim"])
    box = np.asarray(scene["box"], dtype=float)
    n = len(data["mass"])
    pos = np.zeros((n, 3))
    width = min(3, data["pos"].shape[1])
    pos[:, :width] = data["pos"][:, :width] * factors["length"]
    pos -= shift[:3] * factors["length"] if shift.size >= 3 else 0.0
    file_box = (np.resize(box_attr, 3) if box_attr.size else np.zeros(3)) * factors["length"]
    for axis in range(dim):
        if file_box[axis] > 0 and not math.isclose(file_box[axis], box[axis], rel_tol=1e-5):
            raise UserError(f"{path}: Header: BoxSize {_lengths(file_box[:dim])} (sphtest units) but the scene's box "
                            f"is {_lengths(box[:dim])}; expected a snapshot of the run started from that IC")
    pos[:, :dim] = np.mod(pos[:, :dim], box[:dim]) - 0.5 * box[:dim]
    pos[:, dim:] = 0.0
    vel = np.zeros((n, 3))
    vel[:, :width] = data["vel"][:, :width] * factors["velocity"]
    vel[:, dim:] = 0.0
    if flavour == "swift":
        if kgamma is None:
            kgamma = KERNEL_GAMMA["cubic-spline"][int(file_dim) if file_dim is not None else dim]
        fball = data["h"] * factors["length"] * kgamma
    else:
        fball = data["h"] * factors["length"]
    units = Units.from_dict(scene["units"])
    gamma, mu = float(scene["gamma"]), float(scene["mean_molecular_weight"])
    temp = units.T_from_u(data["u"] * factors["specific_energy"], gamma, mu)
    order = np.argsort(data["ids"], kind="stable") if data["ids"] is not None else np.arange(n)
    snap = tipsy.gas_snapshot(time, data["mass"][order] * factors["mass"], pos[order], vel[order],
                              rho=data["rho"][order] * factors["density"], temp=temp[order],
                              hsmooth=0.5 * fball[order], phi=data["phi"][order] * factors["specific_energy"],
                              double_pos=True, double_vel=True)
    return snap
