"""What every code driver shares: the run it is handed, the binary it found, its plan, its cost.

A driver turns sphtest's IC triple (``PREFIX.tipsy``, ``.par``, ``.json``) and the
effective parameters into a run folder in the code's own formats (:meth:`Driver.prepare`:
files, the command, and a table of which sphtest setting became which of the code's
and which has no equivalent), then reads back what the code wrote
(:meth:`Driver.snapshots`, :meth:`Driver.read_snapshot`, :meth:`Driver.cost`).
Binaries are found, in this order: ``--code-path``, ``SPHTEST_<CODE>`` (one or more
paths separated by ``os.pathsep``; a folder stands for the executables in it), the
config file (``$SPHTEST_CODES_CONFIG``, else ``~/.config/sphtest/codes.toml``:
``[swift] paths = ["..."]``), then ``PATH``.
"""
from __future__ import annotations

import math
import os
import shutil
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import UserError
from ..io import params as params_mod, snapshots as snapshot_io, tipsy

try:  # Python 3.11+
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib

DESCRIBE_TIMEOUT = 60.0


class NotApplicable(Exception):
    """The code cannot run this scene (a 1D scene on a 3D-only build...); the message says why."""


@dataclass
class Binary:
    """One executable of a code, where it was found and what it was built with."""

    code: str
    path: str
    source: str                       # "--code-path", "SPHTEST_SWIFT", "config", "PATH"
    version: str | None = None
    build: dict = field(default_factory=dict)
    problem: str | None = None        # why it cannot be used (not executable, no answer)

    def as_dict(self) -> dict:
        return {"code": self.code, "path": self.path, "source": self.source, "version": self.version,
                "build": self.build, "problem": self.problem}


@dataclass
class RunInput:
    """The run sphtest hands to a code: the IC triple, the effective parameters and its scene."""

    par: params_mod.Parameters
    parfile: Path
    scene: dict
    ic_path: Path
    outname: str
    n_steps: int
    delta: float
    out_interval: int
    threads: int = 1
    options: dict = field(default_factory=dict)    # --code-option NAME=VALUE, for the driver

    @property
    def values(self) -> dict:
        return self.par.values

    @property
    def explicit(self) -> dict:
        return self.par.explicit()

    @property
    def t0(self) -> float:
        return float(self.scene.get("t0", 0.0))

    @property
    def t_end(self) -> float:
        return self.t0 + self.n_steps * self.delta

    @property
    def dim(self) -> int:
        return int(self.scene["dim"])

    @property
    def gamma(self) -> float:
        return float(self.scene["gamma"])

    def output_steps(self) -> list[int]:
        """The steps at which sphtest's engine writes snapshots (every iOutInterval and the last)."""
        if self.n_steps == 0:
            return [0]
        if self.out_interval <= 0:
            return [self.n_steps]
        steps = list(range(self.out_interval, self.n_steps + 1, self.out_interval))
        if not steps or steps[-1] != self.n_steps:
            steps.append(self.n_steps)
        return steps

    def time_of(self, step: int) -> float:
        return self.t0 + step * self.delta


@dataclass
class Setting:
    """One row of a driver's mapping: a sphtest setting, what it became in the code (or why nothing)."""

    sphtest: str
    value: object
    code: str | None
    code_value: object = None
    note: str = ""

    @property
    def unmapped(self) -> bool:
        return self.code is None

    def as_dict(self) -> dict:
        return {"sphtest": self.sphtest, "value": self.value, "code": self.code, "code_value": self.code_value,
                "note": self.note}


@dataclass
class Plan:
    """A prepared run folder: the command, its environment, the files it wrote, the mapping."""

    argv: list
    env: dict
    files: list = field(default_factory=list)
    settings: list = field(default_factory=list)   # [Setting]
    logs: list = field(default_factory=list)       # the code's logs, newest lines last (for a hang's report)
    watch: list = field(default_factory=list)      # files outside the folder that show progress

    def warnings(self) -> list[str]:
        """One line per sphtest setting without an equivalent in the code."""
        return [f"{s.sphtest} = {s.value!r}: no equivalent in the code; {s.note}" for s in self.settings
                if s.unmapped]


@dataclass
class SnapshotRef:
    """A snapshot the code wrote, with the sphtest step it stands for."""

    step: int
    time: float
    path: Path

    def as_dict(self) -> dict:
        return {"step": self.step, "time": self.time, "file": self.path.name}


@dataclass
class Cost:
    """What the run cost by the code's own logs (None where they do not say)."""

    steps: int | None = None
    particle_updates: int | None = None
    seconds: float | None = None

    @property
    def seconds_per_update(self) -> float | None:
        if self.seconds is None or not self.particle_updates:
            return None
        return self.seconds / self.particle_updates

    def as_dict(self) -> dict:
        return {"steps": self.steps, "particle_updates": self.particle_updates, "seconds": self.seconds,
                "seconds_per_update": self.seconds_per_update}


# ---------------------------------------------------------------- finding binaries

def config_path() -> Path:
    env = os.environ.get("SPHTEST_CODES_CONFIG")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CONFIG_HOME") or os.path.join(os.path.expanduser("~"), ".config")
    return Path(base) / "sphtest" / "codes.toml"


def config_paths(code: str) -> list[str]:
    """Paths the config file lists for ``code`` (``path = "..."`` or ``paths = [...]``)."""
    path = config_path()
    if not path.is_file():
        return []
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as err:
        raise UserError(f"{path}: {err}; expected a TOML file with [code] path = \"...\" tables") from None
    table = data.get(code, {})
    if not isinstance(table, dict):
        raise UserError(f"{path}: [{code}]: not a table; expected [{code}] paths = [\"...\"]")
    found = table.get("paths", [])
    if isinstance(found, str):
        found = [found]
    if "path" in table:
        found = [table["path"], *found]
    if not isinstance(found, list) or not all(isinstance(p, str) for p in found):
        raise UserError(f"{path}: [{code}].paths: {found!r}; expected a list of strings")
    return found


class Driver:
    """One code. Subclasses set the class attributes and the methods that raise here."""

    name = ""
    title = ""
    needs = ""                  # what a user must install, one line
    executables: tuple = ()     # names looked for on PATH (and in folders)
    slowdown = 5.0              # typical cost over the built-in engine's, for the default budget
    runs = True                 # False: a reader only (snapshots written elsewhere)
    options: dict = {}          # --code-option names: {name: (default, meaning)}

    @property
    def env_var(self) -> str:
        return f"SPHTEST_{self.name.upper()}"

    # -- binaries
    def expand(self, entry: str) -> list[str]:
        """A folder stands for its executables whose names start with one of ``executables``."""
        path = Path(entry).expanduser()
        if path.is_dir():
            return sorted(str(p) for p in path.iterdir() if p.is_file() and os.access(p, os.X_OK)
                          and any(p.name.startswith(n) for n in self.executables))
        return [str(path)]

    def locations(self, explicit=()) -> list[tuple[str, str]]:
        """(path, source) of every candidate, in the order they are tried (``explicit`` alone when given)."""
        out = []
        for entry in explicit:  # given: only these
            out += [(p, "--code-path") for p in self.expand(entry)]
        if not explicit:
            for entry in filter(None, os.environ.get(self.env_var, "").split(os.pathsep)):
                out += [(p, self.env_var) for p in self.expand(entry)]
            for entry in config_paths(self.name):
                out += [(p, f"config {config_path()}") for p in self.expand(entry)]
            for name in self.executables:
                found = shutil.which(name)
                if found:
                    out.append((found, "PATH"))
        seen, unique = set(), []
        for path, source in out:
            key = os.path.realpath(path)
            if key not in seen:
                seen.add(key)
                unique.append((path, source))
        return unique

    def find(self, explicit=()) -> list[Binary]:
        """Every candidate binary, described (a broken one carries its problem)."""
        found = []
        for path, source in self.locations(explicit):
            if not (os.path.isfile(path) and os.access(path, os.X_OK)):
                found.append(Binary(self.name, path, source, problem="not an executable file"))
                continue
            found.append(self.describe(path, source))
        return found

    def describe(self, path: str, source: str) -> Binary:
        """Version and build options of the binary at ``path``."""
        return Binary(self.name, path, source)

    def choose(self, binaries: list[Binary], run: RunInput) -> Binary:
        """The first usable binary that can run ``run``; NotApplicable with every reason otherwise."""
        usable = [b for b in binaries if b.problem is None]
        if not binaries:
            raise UserError(f"--code {self.name}: no binary found (--code-path, {self.env_var}, {config_path()} "
                            f"or PATH: {', '.join(self.executables)}); expected {self.needs}")
        if not usable:
            raise UserError(f"--code {self.name}: {binaries[0].path}: {binaries[0].problem}; expected {self.needs}")
        reasons = []
        for binary in sorted(usable, key=self.preference):
            why = self.cannot_run(run, binary)
            if why is None:
                return binary
            reasons.append(why)
        if len(usable) == 1:
            raise NotApplicable(reasons[0])
        raise NotApplicable(self.none_fits(run, usable, reasons))

    def none_fits(self, run: RunInput, binaries: list[Binary], reasons: list[str]) -> str:
        """Why none of several binaries can run ``run`` (one line)."""
        return f"none of the {len(binaries)} {self.name} binaries fits: " + "; ".join(reasons)

    def check_options(self, options: dict) -> None:
        """Refuse, in one line, a --code-option the driver does not know."""
        for key in options:
            if key not in self.options:
                known = ", ".join(f"{k} ({v[1]})" for k, v in self.options.items()) or "none"
                raise UserError(f"--code-option {key}: not an option of the {self.name} driver; expected one of: "
                                f"{known}")

    def option(self, run: RunInput, name: str):
        """A --code-option's value, else its default."""
        return run.options.get(name, self.options[name][0])

    def cannot_run(self, run: RunInput, binary: Binary) -> str | None:
        """Why ``binary`` cannot run this scene at all (None: it can)."""
        return None

    def preference(self, binary: Binary) -> int:
        """Sort key among binaries that fit (lower first); the order found otherwise."""
        return 0

    def version_of(self, binary: Binary) -> str:
        return binary.version or "unknown"

    # -- one run
    def prepare(self, run: RunInput, binary: Binary, folder: Path) -> Plan:
        raise NotImplementedError

    def collect(self, run: RunInput, folder: Path) -> None:
        """After the run: turn outputs sphtest cannot read into ones it can (PySPH's .npz into Tipsy)."""

    def snapshots(self, run: RunInput, folder: Path) -> list[SnapshotRef]:
        raise NotImplementedError

    def read_snapshot(self, path, scene: dict):
        return snapshot_io.read(path, scene)

    def cost(self, run: RunInput, folder: Path) -> Cost:
        return Cost()

    # -- the module interface of sphtest.codes (codes/__init__.py): a run folder from an IC
    # triple, started as `sphtest run PARFILE --code NAME`, read back through its run record
    def describe_code(self) -> dict:
        """``{"code", "version", "build"}`` of the first usable binary found (``problem`` when none is)."""
        found = self.find()
        usable = [b for b in found if b.problem is None]
        if not usable:
            why = found[0].problem if found else f"no binary found ({self.env_var}, config, PATH)"
            return {"code": self.name, "version": None, "build": {}, "problem": why}
        return {"code": self.name, "version": usable[0].version, "build": usable[0].build, "binary": usable[0].path}

    def prepare_folder(self, prefix, folder, parameters: dict | None = None) -> Path:
        """The built-in engine's run folder (the IC and its .par, ``parameters`` on top); the code's files
        are written beside them when the run starts."""
        from . import builtin

        return builtin.prepare(prefix, folder, parameters)

    def command_for(self, parfile, threads: int = 0) -> list[str]:
        """``sphtest run PARFILE --code NAME``: the code prepared, run watched and recorded."""
        import sys

        if not self.runs:
            raise UserError(f"{self.name}: {self.title} reads snapshots only; there is nothing to run")
        return [sys.executable, "-m", "sphtest.cli", "run", str(parfile), "--code", self.name, "--threads",
                str(threads), "--quiet"]

    def recorded_snapshots(self, folder, outname: str) -> dict:
        """``{step: path}`` from the run record (none before a run)."""
        from .external import read_record

        record = read_record(Path(folder), outname) or {}
        return {int(s["step"]): Path(folder) / s["file"] for s in record.get("snapshots", [])}

    def read_beside_its_sidecar(self, path):
        """A snapshot of this code in sphtest's units, with the scene of the sidecar found beside it."""
        from ..io import scene as scenes

        return self.read_snapshot(path, scenes.load_scene(scenes.find_sidecar(path)))

    def recorded_cost(self, folder, outname: str) -> dict:
        """The suite's cost keys from the run record (None where the code's logs do not say)."""
        from .external import read_record

        cost = (read_record(Path(folder), outname) or {}).get("cost") or {}
        return {"particle_steps": cost.get("particle_updates"), "density_interactions": None,
                "force_interactions": None, "neighbour_interactions": None, "steps": cost.get("steps"),
                "engine_seconds": cost.get("seconds")}

    def interface(self) -> tuple:
        """(describe, prepare, command, snapshots, read_snapshot, cost) as module functions."""
        return (self.describe_code, self.prepare_folder, self.command_for, self.recorded_snapshots,
                self.read_beside_its_sidecar, self.recorded_cost)


def run_help(argv: list, timeout: float = DESCRIBE_TIMEOUT) -> tuple[int | None, str]:
    """(exit code, stdout + stderr) of a short command such as ``swift --help``; (None, why) if it fails."""
    try:
        out = subprocess.run(argv, capture_output=True, timeout=timeout, stdin=subprocess.DEVNULL, check=False)
    except (OSError, subprocess.SubprocessError) as err:
        return None, str(err)
    return out.returncode, (out.stdout + out.stderr).decode(errors="replace")


def tipsy_steps(folder: Path, outname: str) -> dict[int, Path]:
    """``{step: path}`` of ``<outname>.NNNNN`` files (pkdgrav3's and sphtest's snapshot names)."""
    out = {}
    for p in folder.glob(f"{outname}.[0-9][0-9][0-9][0-9][0-9]"):
        out[int(p.suffix[1:])] = p
    return dict(sorted(out.items()))


def read_tipsy_time(path: Path) -> float:
    return float(tipsy.read_header(path)["time"])


def finite_or_none(value):
    try:
        value = float(value)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None
