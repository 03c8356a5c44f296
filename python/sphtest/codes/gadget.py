"""Gadget-style HDF5 (Gadget-4, GIZMO, AREPO): a reader, so `sphtest compare` scores their snapshots.

sphtest does not drive these codes: run them yourself from the IC (``PartType0`` with
Coordinates in [0, L), Velocities, Masses, InternalEnergy, SmoothingLength, ParticleIDs;
see docs/codes/gadget.md) and score their ``snapshot_NNN.hdf5`` with
``sphtest compare SNAP --ic PREFIX.json``. Units come from the file's ``Parameters``
(or ``Header``) group: ``UnitLength_in_cm``, ``UnitMass_in_g``, ``UnitVelocity_in_cm_per_s``.
"""
from __future__ import annotations

from . import base
from ..io import hdf5


class Gadget(base.Driver):
    name = "gadget"
    title = "Gadget-style HDF5 reader (Gadget-4, GIZMO, AREPO)"
    needs = "h5py (pip install 'sphtest[hdf5]'); the code itself is run by you"
    runs = False

    def find(self, explicit=()) -> list[base.Binary]:
        try:
            import h5py
        except ImportError:
            return [base.Binary(self.name, "h5py", "reader", problem="h5py is not installed "
                                                                    "(pip install 'sphtest[hdf5]')")]
        return [base.Binary(self.name, "h5py", "reader", version=f"h5py {h5py.__version__}",
                            build={"reads": "PartType0 of Gadget-style HDF5, split files BASE.N.hdf5"})]

    def read_snapshot(self, path, scene: dict):
        return hdf5.read(path, scene)


DRIVER = Gadget()
NAME = DRIVER.name
# The module interface every driver has (sphtest.codes).
describe, prepare, command, snapshots, read_snapshot, cost = DRIVER.interface()
