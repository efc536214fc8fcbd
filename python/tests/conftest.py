"""Shared helpers: the repository's fixtures and the `cgrail` binary the Python package is checked against."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FIXTURES = ROOT / "fixtures"


def cgrail_binary() -> str:
    """The CLI built from this tree: $CGRAIL_BIN, $CGRAIL_RELEASE_BIN (CI), else target/{release,debug}/cgrail."""
    for var in ("CGRAIL_BIN", "CGRAIL_RELEASE_BIN"):
        if os.environ.get(var):
            return os.environ[var]
    for profile in ("release", "debug"):
        p = ROOT / "target" / profile / "cgrail"
        if p.is_file():
            return str(p)
    found = shutil.which("cgrail")
    if found:
        return found
    pytest.fail("no cgrail binary to compare with: run `cargo build --release` or set CGRAIL_BIN")


@pytest.fixture(scope="session")
def cli():
    """Run the cgrail CLI with arguments; returns the completed process (raises on a non-zero exit)."""
    exe = cgrail_binary()

    def call(*args, check=True):
        return subprocess.run([exe, *map(str, args)], capture_output=True, text=True, check=check)

    return call


@pytest.fixture(params=["bandit", "c-grail", "c-transfer", "smart-c-bandit"])
def fixture_path(request) -> Path:
    return FIXTURES / f"{request.param}-seed0.mcap"
