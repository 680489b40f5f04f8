"""Shared fixtures of the Python module's tests: the CLI (TURNSTYLE_CLI, set by CTest) and a
synthetic chess folder written by it."""
import json
import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]
FIXTURES = REPO / "tests" / "fixtures"


def cli_path():
    path = os.environ.get("TURNSTYLE_CLI")
    if not path:
        pytest.skip("TURNSTYLE_CLI is not set (CTest sets it)")
    return path


def run_cli(*args, check=True):
    """The CLI's stdout; with --json among args, its parsed document."""
    r = subprocess.run([cli_path(), *map(str, args)], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"turnstyle {' '.join(map(str, args))}: exit {r.returncode}\n{r.stderr}")
    return json.loads(r.stdout) if "--json" in args else r.stdout


@pytest.fixture(scope="session")
def chess(tmp_path_factory):
    """Three synthetic chess sets (15 Draco GLB pieces) and their manifest."""
    d = tmp_path_factory.mktemp("chess")
    run_cli("synth", "chess", "-o", d, "--sets", 3, "--seed", 5)
    return d


def assert_same_library(a, b, tmp_path):
    """Two library files hold the same shapes in the same order: the exported manifests, the
    counts, and the model trained from each (byte for byte) agree."""
    import turnstyle
    run_cli("library", "export", a, tmp_path / "a.csv")
    run_cli("library", "export", b, tmp_path / "b.csv")
    assert (tmp_path / "a.csv").read_text() == (tmp_path / "b.csv").read_text()
    ia, ib = run_cli("library", "info", a, "--json"), run_cli("library", "info", b, "--json")
    for key in ("shapes", "styles", "functions", "options"):
        assert ia[key] == ib[key], key
    turnstyle.train(tmp_path / "a.model", library=str(a), descriptors="outline")
    turnstyle.train(tmp_path / "b.model", library=str(b), descriptors="outline")
    assert (tmp_path / "a.model").read_bytes() == (tmp_path / "b.model").read_bytes()
