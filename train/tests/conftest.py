"""Shared fixtures: the committed PNVS sample with layout maps drawn by the `pnvs` binary."""

import os
import shutil
import subprocess

import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SAMPLE = os.path.join(ROOT, "tests", "data", "pnvs")


def pnvs_binary():
    """The `pnvs` command: $PNVS_BIN, or the release build (built if missing)."""
    if os.environ.get("PNVS_BIN"):
        return os.environ["PNVS_BIN"]
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    subprocess.run(["cargo", "build", "--release", "--quiet", "-p", "pnvs-cli"], cwd=ROOT, check=True)
    return os.path.join(target, "release", "pnvs")


@pytest.fixture(scope="session")
def sample_sets(tmp_path_factory):
    """Copies of the committed easy and hard sample (128x256) with their layout maps."""
    out = tmp_path_factory.mktemp("pnvs")
    binary = pnvs_binary()
    sets = []
    for name in ("easy", "hard"):
        folder = os.path.join(out, name)
        shutil.copytree(os.path.join(SAMPLE, name), folder)
        subprocess.run([binary, "layout-maps", folder, "--resolution", "128x256"], check=True,
                       stdout=subprocess.DEVNULL)
        sets.append(folder)
    return sets
