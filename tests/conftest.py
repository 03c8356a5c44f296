"""Shared test fixtures: the data the tests read lives in tests/data, inside the repository."""
import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


DATA = Path(__file__).resolve().parent / "data"


@pytest.fixture(scope="session", autouse=True)
def _cache_of_the_tests(tmp_path_factory):
    """The tests fill a cache of their own (verbs and their subprocesses read
    $SPHTEST_CACHE), never the user's ~/.cache/sphtest."""
    mp = pytest.MonkeyPatch()
    mp.setenv("SPHTEST_CACHE", str(tmp_path_factory.mktemp("sphtest-cache")))
    yield
    mp.undo()


@pytest.fixture(scope="session")
def thesis_dir() -> Path:
    """The thesis's parameter files and ICs, shipped with the tests (tests/data/README.md)."""
    return DATA / "thesis"


def sphtest_env(**extra) -> dict:
    """Environment for a `python -m sphtest.cli` child: the sphtest this test imported
    (installed, or a source tree with the engine built in place) first on the path."""
    import sphtest

    root = str(Path(sphtest.__file__).resolve().parents[1])
    env = dict(os.environ, **extra)
    env["PYTHONPATH"] = os.pathsep.join([root] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])
    return env


def one_line_error(capsys, argv, code=2) -> str:
    """Run the CLI in-process; its stderr must be one line (no traceback), its exit ``code``."""
    from sphtest.cli import main

    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert exit_info.value.code == code, err
    assert len(err) == 1 and err[0].startswith("sphtest: error: "), err
    return err[0]
