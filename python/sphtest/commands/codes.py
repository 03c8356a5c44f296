"""`sphtest codes`: the code drivers, the binaries each finds, their versions and build options."""
from __future__ import annotations

import json

import click

from . import SHORT_HELP

def _build_text(build: dict) -> str:
    keep = {k: v for k, v in build.items() if k not in ("configure", "cflags", "gamma")}
    return ", ".join(f"{k}={v}" for k, v in keep.items())


@click.command("codes", short_help=SHORT_HELP["codes"])
@click.option("--code-path", "code_paths", multiple=True, metavar="BIN",
              help="Also describe this binary (or folder of binaries) for every driver it could be.")
@click.option("--json", "as_json", is_flag=True, help="One JSON object (drivers with their binaries) on stdout.")
def command(code_paths, as_json):
    """List the codes sphtest can run (or read) and the binaries it finds for each.

    Binaries are looked for in --code-path, then SPHTEST_<CODE> (paths separated by ':';
    a folder stands for the executables in it; pysph: a Python with PySPH, or a venv
    folder), then the config file ($SPHTEST_CODES_CONFIG, else
    ~/.config/sphtest/codes.toml with tables like [swift] paths = ["/opt/swift/3d/swift"]),
    then PATH. Each binary is shown with its version and build options (SWIFT: dimension,
    adiabatic index, scheme and kernel, read from `swift --help`).
    """
    from .. import codes
    from ..codes import base

    out = []
    for name in codes.names():
        module = codes.get(name)
        driver = getattr(module, "DRIVER", None)
        if driver is None:  # the built-in engine: part of sphtest
            info = module.describe()
            out.append({"code": name, "title": "sphtest's built-in engine", "runs": True, "needs": "nothing",
                        "env_var": None, "binaries": [base.Binary(name, "sphtest", "package", info["version"],
                                                                  info["build"]).as_dict()]})
            continue
        binaries = driver.find(code_paths if driver.runs else ())
        out.append({"code": name, "title": driver.title, "runs": driver.runs, "needs": driver.needs,
                    "env_var": driver.env_var, "binaries": [b.as_dict() for b in binaries]})
    if as_json:
        click.echo(json.dumps({"config": str(base.config_path()), "codes": out}, indent=1))
        return 0
    click.echo(f"config file: {base.config_path()}")
    for entry in out:
        mode = "" if entry["runs"] else " (reads snapshots only)"
        click.echo(f"\n{entry['code']}: {entry['title']}{mode}")
        if not entry["binaries"]:
            click.echo(f"  no binary found (--code-path, {entry['env_var']}, the config file, PATH)")
            click.echo(f"  needs {entry['needs']}")
        for b in entry["binaries"]:
            if b["problem"]:
                click.echo(f"  {b['path']} [{b['source']}]: unusable: {b['problem']}")
            else:
                click.echo(f"  {b['path']} [{b['source']}]: version {b['version']}; {_build_text(b['build'])}")
    return 0
