"""Any snapshot sphtest scores, its format recognised by content: Tipsy, SWIFT HDF5, Gadget HDF5.

``read(path, scene)`` returns a :class:`sphtest.io.tipsy.Snapshot` in the scene's
code units whatever wrote the file; the HDF5 conversions are in :mod:`sphtest.io.hdf5`.
"""
from __future__ import annotations

from pathlib import Path

from . import hdf5, tipsy
from ..errors import UserError

FORMATS = {"tipsy": "Tipsy (pkdgrav3, sphtest)", "swift": "SWIFT HDF5",
           "gadget": "Gadget-style HDF5 (Gadget-4, GIZMO, AREPO)"}
KNOWN = "Tipsy, SWIFT HDF5 or Gadget-style HDF5 (Gadget-4, GIZMO, AREPO)"


def _check_file(path: Path) -> None:
    if not path.exists():
        raise UserError(f"{path}: file not found; expected a snapshot ({KNOWN})")
    if path.is_dir():
        raise UserError(f"{path}: is a directory; expected a snapshot file ({KNOWN})")


def detect(path) -> str:
    """"tipsy", "swift" or "gadget", from the file's bytes; one line naming the known formats otherwise."""
    path = Path(path)
    _check_file(path)
    if hdf5.is_hdf5(path):
        h5py = hdf5.h5py_module(path)
        try:
            with h5py.File(path, "r") as handle:
                flavour = hdf5.flavour_of(handle)
        except OSError as err:
            raise UserError(f"{path}: unreadable HDF5 ({err}); expected a snapshot ({KNOWN})") from None
        if flavour is None:
            raise UserError(f"{path}: HDF5 without Header and PartType0 groups; expected a snapshot ({KNOWN})")
        return flavour
    try:
        tipsy.read_header(path)
    except UserError as err:
        reason = str(err).split(": ", 1)[-1]
        raise UserError(f"{path}: not a snapshot format sphtest knows (as Tipsy: {reason}); "
                        f"expected {KNOWN}") from None
    return "tipsy"


def read(path, scene: dict | None = None, kernel_gamma: float | None = None) -> tipsy.Snapshot:
    """The snapshot at ``path`` in sphtest's units; HDF5 needs the ``scene`` (units, gamma, mu, box)."""
    kind = detect(path)
    if kind == "tipsy":
        return tipsy.read(path)
    if scene is None:
        raise UserError(f"{path}: a {FORMATS[kind]} snapshot needs its IC's sidecar for units, gamma and box; "
                        "expected --ic PREFIX.json")
    return hdf5.read(path, scene, kernel_gamma_value=kernel_gamma)
