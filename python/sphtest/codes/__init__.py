"""The codes a run can use: one driver module each, found by name.

A driver is a module ``codes/<name>.py`` that gives sphtest what it needs of a code,
from an IC triple (``PREFIX.tipsy``, ``PREFIX.par``, ``PREFIX.json``, as ``sphtest ic``
writes it) to scored snapshots:

- ``NAME``: the code's name, as ``compare`` records it;
- ``describe() -> dict``: what the code is: ``{"code", "version", "build": {...}}``;
- ``prepare(prefix, folder, parameters) -> Path``: a run folder holding the IC and
  the run's parameter file (the IC's own, with ``parameters`` on top), returned;
- ``command(parfile, threads) -> list[str]``: the command line that runs that
  parameter file in its folder;
- ``snapshots(folder, outname) -> {step: Path}``: the snapshots the run wrote;
- ``read_snapshot(path) -> tipsy.Snapshot``: one of them as sphtest's snapshot;
- ``cost(folder, outname) -> dict``: ``steps``, ``particle_steps`` (particle
  updates), ``engine_seconds`` and the interaction counts where the code logs them
  (None where not).

The built-in engine (``builtin``) also runs in the calling process
(``settings``, ``run``): ``sphtest run`` is exactly that. Adding a code is one module
and its name in ``_DRIVERS``.

Another code's module also has ``DRIVER``, a :class:`sphtest.codes.base.Driver`: how
its binaries are found and described, which scenes a binary can run, how sphtest's
settings map to the code's, and how its outputs and logs read back. Its ``command``
is ``sphtest run PARFILE --code NAME``, which prepares the code's own files beside the
outputs and runs the code watched (:mod:`sphtest.codes.external`), and its
``snapshots``, ``cost`` come from the run record that writes.
"""
from __future__ import annotations

import importlib

from ..errors import UserError

# {code name: driver module}, in the order `sphtest codes` lists them.
_DRIVERS = {"sphtest": "builtin", "pkdgrav3": "pkdgrav3", "swift": "swift", "pysph": "pysph", "gadget": "gadget"}
# Other names a user may give (--code builtin is the built-in engine).
_ALIASES = {"builtin": "sphtest"}


def names() -> tuple:
    """The codes sphtest has drivers for."""
    return tuple(_DRIVERS)


def canonical(name: str) -> str:
    """The registry's name of code ``name`` (``builtin`` is ``sphtest``)."""
    return _ALIASES.get(name, name)


def is_builtin(name: str | None) -> bool:
    return name is None or canonical(name) == "sphtest"


def get(name: str):
    """The driver module of code ``name``; a one-line error lists the codes."""
    name = canonical(name)
    if name not in _DRIVERS:
        raise UserError(f"--code {name}: unknown code; expected one of {', '.join(_DRIVERS)} (or builtin)")
    return importlib.import_module(f".{_DRIVERS[name]}", __name__)
