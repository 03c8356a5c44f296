"""Shared test fixtures: where ../shared lives (beside the checkout, also in CI)."""
import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def shared_path() -> Path:
    env = os.environ.get("SPHTEST_SHARED")
    path = Path(env) if env else REPO.parent / "shared"
    if not (path / "fixtures").is_dir():
        raise RuntimeError(f"shared fixtures not found at {path}; set SPHTEST_SHARED")
    return path


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    return shared_path()


@pytest.fixture(scope="session")
def thesis_dir(shared_dir) -> Path:
    return shared_dir / "fixtures" / "thesis"


@pytest.fixture(scope="session")
def pkdgrav_tables(shared_dir) -> Path:
    return shared_dir / "fixtures" / "pkdgrav3"


def sphtest_env(**extra) -> dict:
    """Environment for a `python -m sphtest.cli` child: the sphtest this test imported
    (installed, or a source tree with the engine built in place) first on the path."""
    import sphtest

    root = str(Path(sphtest.__file__).resolve().parents[1])
    env = dict(os.environ, **extra)
    env["PYTHONPATH"] = os.pathsep.join([root] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])
    return env
