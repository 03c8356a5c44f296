"""A fake SWIFT: reads its YAML and HDF5 IC, runs sphtest's engine, writes SWIFT snapshots and timesteps.

    fake_swift.py --config 'CONFIGURE OPTIONS' [--help] [--hydro --threads=N --limiter --sync] PARAMS.yml
"""
from __future__ import annotations

import math
import sys
import time
from fractions import Fraction

import h5py
import numpy as np

import fake_common
from sphtest.engine import EngineConfig

KERNEL_GAMMA = {1: 1.732051, 2: 1.778002, 3: 1.825742}  # cubic spline
VOLUME = {1: 2.0, 2: math.pi, 3: 4.0 * math.pi / 3.0}


def greeting(config: str) -> str:
    return (" Welcome to the cosmological hydrodynamical code (a fake)\n"
            " Version : 0.0-fake\n Revision: fake, Branch: none, Date: today\n\n"
            f" Config. options: '{config}'\n\n Compiler: none\n CFLAGS  : '-O0'\n")


def read_yaml(path: str) -> dict:
    """SWIFT's two-level YAML: ``Section:`` then ``  key: value`` lines."""
    out, section = {}, None
    for line in open(path):
        line = line.split("#", 1)[0].rstrip()
        if not line.strip():
            continue
        key, _, value = line.strip().partition(":")
        if not line.startswith(" "):
            section = out.setdefault(key, {})
        else:
            value = value.strip()
            try:
                section[key] = float(value) if any(c in value for c in ".e") else int(value)
            except ValueError:
                section[key] = value
    return out


def options(config: str) -> dict:
    opts = {"with-hydro-dimension": "3", "with-adiabatic-index": "5/3"}
    for token in config.split():
        key, _, value = token.lstrip("-").partition("=")
        opts[key] = value
    return opts


def main(argv: list) -> int:
    config = argv[argv.index("--config") + 1]
    if "--help" in argv or "-h" in argv:
        print(greeting(config) + "\nUsage: swift [options] param-file")
        return 0
    print(greeting(config), flush=True)
    opts = options(config)
    dim = int(opts["with-hydro-dimension"])
    gamma = float(Fraction(opts["with-adiabatic-index"]))
    kgamma = KERNEL_GAMMA[dim]
    par = read_yaml(argv[-1])
    sph, ti, snaps = par["SPH"], par["TimeIntegration"], par["Snapshots"]
    with h5py.File(par["InitialConditions"]["file_name"], "r") as f:
        assert int(f["Header"].attrs["Dimension"]) == dim, "ICs dimensionality does not match"
        box = np.asarray(f["Header"].attrs["BoxSize"], dtype=float)
        units = {k: float(v) for k, v in f["Units"].attrs.items()}
        p = f["PartType0"]
        ids = p["ParticleIDs"][:]
        pos = p["Coordinates"][:] - 0.5 * box
        pos[:, dim:] = 0.0
        vel = p["Velocities"][:].astype(float)
        mass = p["Masses"][:].astype(float)
        u = p["InternalEnergy"][:].astype(float)
    fake_common.hang_or_crash("after reading the IC")
    alpha = float(sph.get("viscosity_alpha", 0.8))
    n_smooth = VOLUME[dim] * (kgamma * float(sph["resolution_eta"])) ** dim
    cfg = EngineConfig(dim=dim, box=tuple(box),
                       n_smooth=n_smooth, alpha=alpha, beta=2.0 * alpha, gamma=gamma,
                       eta_courant=4.0 * float(sph["CFL_condition"]), accel_step=False,
                       rung_limiter="--limiter" in argv, threads=1)
    times = [float(line) for line in open(snaps["output_list"]) if line.strip() and not line.startswith("#")]
    rows = []

    def output(eng, index):
        st = eng.state()
        name = f"{snaps['basename']}_{index:04d}.hdf5"
        with h5py.File(name, "w") as f:
            hdr = f.create_group("Header")
            hdr.attrs["BoxSize"] = box
            hdr.attrs["Time"] = st["time"]
            hdr.attrs["Code"] = "SWIFT"
            hdr.attrs["Dimension"] = dim
            hdr.attrs["NumPart_ThisFile"] = [len(mass), 0, 0, 0, 0, 0, 0]
            hdr.attrs["NumFilesPerSnapshot"] = 1
            grp = f.create_group("Units")
            for key, value in units.items():
                grp.attrs[key] = value
            f.create_group("HydroScheme").attrs["Kernel gamma"] = kgamma
            out = f.create_group("PartType0")
            xyz = np.zeros((len(mass), 3))
            xyz[:, :dim] = np.mod(st["pos"][:, :dim] + 0.5 * box[:dim], box[:dim])
            v = np.zeros((len(mass), 3))
            v[:, :dim] = st["vel"][:, :dim]
            order = np.argsort(-ids)  # SWIFT keeps its own order; the reader sorts by ID
            out["Coordinates"] = xyz[order]
            out["Velocities"] = v[order].astype(np.float32)
            out["Masses"] = st["mass"][order].astype(np.float32)
            out["SmoothingLengths"] = (st["fball"] / kgamma)[order].astype(np.float32)
            out["InternalEnergies"] = st["u"][order].astype(np.float32)
            out["Densities"] = st["rho"][order].astype(np.float32)
            out["ParticleIDs"] = ids[order]
        print(f"writing snapshot {name}", flush=True)

    def step(n, rec, eng):
        rows.append(f"{n:8d} {eng.time:14.6e} 1.0 0.0 {rec.dt_max:14.6e} 40 48 {rec.particle_updates:12d} "
                    f"0 0 0 0 {1000.0 * rec.wall_seconds:12.3f} 0 0.0")

    started = time.perf_counter()
    fake_common.run(pos, vel, mass, u, cfg, float(ti["time_begin"]), float(ti["time_end"]), float(ti["dt_max"]),
                    times, output, step)
    with open(f"{par['Statistics']['timestep_file_name']}.txt", "w") as fh:
        fh.write("# Step Time Scale-factor Redshift Time-step Time-bins Updates g-Updates s-Updates sink "
                 "b-Updates Wall-clock Props Dead\n")
        fh.write(f"{0:8d} {float(ti['time_begin']):14.6e} 1.0 0.0 0.0 0 0 {len(mass):12d} 0 0 0 0 "
                 f"{0.0:12.3f} 0 0.0\n")
        fh.write("\n".join(rows) + "\n")
    print(f"done in {time.perf_counter() - started:.2f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
