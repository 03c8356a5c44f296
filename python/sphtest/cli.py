"""The ``sphtest`` command line: one click command per verb.

Each verb lives in ``sphtest/commands/<verb>.py`` and exposes a click command
named ``command``; this file only groups them and turns user errors into one line.
"""
from __future__ import annotations

import importlib
import os
import sys

# Before numpy loads: numpy's and scipy's OpenBLAS pools each keep a thread spinning
# for a while after a BLAS call (IC builds make some), which takes a core from the
# engine's threads on a small machine. The engine does no BLAS; one thread is enough.
# (benchmarks/engine_throughput.py sets it too, so `run_all.py`'s timing of
# `sphtest run` is what a user gets.)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import click  # noqa: E402

from . import __version__  # noqa: E402
from .commands import SHORT_HELP  # noqa: E402
from .errors import UserError  # noqa: E402


class _LazyGroup(click.Group):
    """Imports a verb's module only when that verb runs: a suite or sweep starts the
    CLI hundreds of times, and scipy is slow to import. ``sphtest --help`` lists the
    verbs from ``commands.SHORT_HELP`` without importing any."""

    def list_commands(self, ctx):
        return list(SHORT_HELP)

    def get_command(self, ctx, name):
        if name not in SHORT_HELP:
            return None
        return importlib.import_module(f".commands.{name}", __package__).command

    def format_commands(self, ctx, formatter):
        with formatter.section("Commands"):
            formatter.write_dl(list(SHORT_HELP.items()))


@click.group(cls=_LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="sphtest")
def cli():
    """sphtest: make glasses and ICs, run SPH tests, score them against exact solutions."""


def main(argv=None):
    try:
        rv = cli.main(args=argv, prog_name="sphtest", standalone_mode=False)
    except UserError as err:
        click.echo(f"sphtest: error: {err}", err=True)
        sys.exit(err.exit_code)
    except BrokenPipeError:  # `sphtest ... | head`: the reader left; nothing to say
        sys.stderr.close()
        sys.exit(141)
    except OSError as err:  # the file system refused (full, read-only, missing folder): one line, no traceback
        from .io.files import os_error_reason
        place = err.filename if err.filename is not None else "sphtest"
        click.echo(f"sphtest: error: {place}: {os_error_reason(err)}", err=True)
        sys.exit(2)
    except MemoryError:
        click.echo("sphtest: error: out of memory; expected inputs that fit in this machine's memory", err=True)
        sys.exit(2)
    except click.exceptions.Abort:
        click.echo("sphtest: aborted", err=True)
        sys.exit(130)
    except click.ClickException as err:
        err.show()
        sys.exit(err.exit_code)
    # In non-standalone mode click returns ctx.exit(code)'s code (or the command's value).
    sys.exit(rv if isinstance(rv, int) else 0)


if __name__ == "__main__":
    main()
