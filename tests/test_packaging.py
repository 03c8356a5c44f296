"""pyproject.toml says what is true: the Python versions, and every module the package imports."""
import ast
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

REPO = Path(__file__).resolve().parents[1]
PROJECT = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
# Distribution name -> the module it installs, where they differ.
MODULE_OF = {"dask[distributed]": "distributed"}


def _module(requirement: str) -> str:
    name = re.split(r"[<>=; ]", requirement)[0]
    return MODULE_OF.get(name, name.split("[")[0]).lower()


def _floor() -> tuple:
    match = re.fullmatch(r">=\s*(\d+)\.(\d+)", PROJECT["requires-python"].strip())
    assert match, PROJECT["requires-python"]
    return int(match.group(1)), int(match.group(2))


def _sources():
    for folder in ("python", "tests", "benchmarks"):
        yield from sorted((REPO / folder).rglob("*.py"))


def test_requires_python_is_the_test_extras_floor_and_every_file_parses_there():
    # pynbody 2 (the test extra) has no release for Python 3.9: 3.10 is the oldest that installs.
    assert any(r.replace(" ", "").startswith("pynbody>=2") for r in PROJECT["optional-dependencies"]["test"])
    assert _floor() == (3, 10)
    classifiers = {c.rsplit(" ", 1)[-1] for c in PROJECT["classifiers"] if c.count("::") == 2}
    assert f"{_floor()[0]}.{_floor()[1]}" in classifiers
    for path in _sources():
        ast.parse(path.read_text(encoding="utf-8"), str(path), feature_version=_floor())


def _is_optional(node, parents) -> bool:
    """An import inside ``try: ... except ImportError`` (or ModuleNotFoundError) is optional."""
    for parent in parents.get(node, []):
        if isinstance(parent, ast.Try):
            for handler in parent.handlers:
                names = ast.unparse(handler.type) if handler.type is not None else ""
                if "ImportError" in names or "ModuleNotFoundError" in names:
                    return True
    return False


def _imports(path: Path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    parents: dict = {}

    def walk(node, chain):
        for child in ast.iter_child_nodes(node):
            parents[child] = chain + [node]
            walk(child, chain + [node])
    walk(tree, [])
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
        else:
            continue
        for name in names:
            yield name.split(".")[0], _is_optional(node, parents)


def test_every_module_the_package_imports_is_a_dependency():
    declared = {_module(d) for d in PROJECT["dependencies"]}
    extras = [d for name, deps in PROJECT["optional-dependencies"].items() if name != "test" for d in deps]
    declared |= {_module(d) for d in extras}  # dask: sweep --scheduler
    declared |= {"sphtest"}
    missing = set()
    for path in sorted((REPO / "python" / "sphtest").rglob("*.py")):
        for module, optional in _imports(path):
            if module in sys.stdlib_module_names or optional:
                continue
            if module.lower() not in declared:
                missing.add((module, path.relative_to(REPO).as_posix()))
    assert not missing, f"imported but not in [project].dependencies: {sorted(missing)}"
    assert "tqdm" in declared  # the progress displays


def test_default_results_folders_are_ignored_by_git():
    if shutil.which("git") is None or not (REPO / ".git").exists():
        pytest.skip("not a git checkout")
    for path in ("sphtest-results/smoke/index.html", "tests/sphtest-results/sweep-x/results.csv"):
        done = subprocess.run(["git", "-C", str(REPO), "check-ignore", "-q", path], timeout=30)
        assert done.returncode == 0, f"{path} is not ignored: `sphtest suite smoke` in the checkout would dirty it"
