"""Fixtures of the place_cloud tests: the repository, ../shared beside it, the
release binary. Tests that need ../shared skip with a message when it is absent,
and fail instead when PLACE_CLOUD_REQUIRE_SHARED=1 (as in CI)."""

import json
import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
SHARED = REPO.parent / "shared"
# The objects of the CLI comparisons: several categories, one repeated.
OBJECTS = "monitor,keyboard,mouse,book:2,cup"


def shared_cloud(rel):
    """A file under ../shared/clouds, or a skip (a failure when it is required)."""
    path = SHARED / "clouds" / rel
    if path.is_file():
        return path
    msg = f"{path} is absent (real-cloud tests need ../shared beside the repository)"
    if os.environ.get("PLACE_CLOUD_REQUIRE_SHARED") == "1":
        pytest.fail(msg + "; PLACE_CLOUD_REQUIRE_SHARED=1 requires it")
    pytest.skip(msg)


def binary():
    """The CLI, built by `cargo build --release` (PLACE_CLOUD_BIN overrides)."""
    path = pathlib.Path(os.environ.get("PLACE_CLOUD_BIN", REPO / "target" / "release" / "place-cloud"))
    if not path.is_file():
        pytest.fail(f"{path} is missing: run `cargo build --release` first")
    return path


def run_cli(*args):
    """Runs the CLI; returns (exit code, stdout, stderr)."""
    p = subprocess.run([str(binary()), *map(str, args)], capture_output=True, text=True, cwd=REPO)
    return p.returncode, p.stdout, p.stderr


def cli_message(stderr):
    """The CLI's error message without its `place-cloud: error: ` prefix."""
    line = stderr.strip().splitlines()[-1]
    prefix = "place-cloud: error: "
    assert line.startswith(prefix), stderr
    return line[len(prefix):]


@pytest.fixture(scope="session")
def office1():
    return shared_cloud("pcl/office1.pcd")


@pytest.fixture(scope="session")
def office1_cli(office1):
    """The CLI's arrangement.json of office1, seed 3."""
    code, out, err = run_cli(office1, "--objects", OBJECTS, "--seed", 3, "--json")
    assert code == 0, err
    return json.loads(out)
