"""Shared fixtures: the `snakephase` binary the package is checked against.

The binary is `$SNAKEPHASE_BIN` when set, otherwise the workspace's debug
build (`$CARGO_TARGET_DIR/debug/snakephase` or `target/debug/snakephase`).
"""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def binary() -> pathlib.Path:
    env = os.environ.get("SNAKEPHASE_BIN")
    if env:
        return pathlib.Path(env)
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    if not target.is_absolute():
        target = ROOT / target
    return target / "debug" / "snakephase"


class Cli:
    """Runs the binary in a folder of its own."""

    def __init__(self, path: pathlib.Path, cwd: pathlib.Path) -> None:
        self.path = path
        self.cwd = cwd

    def __call__(self, *args: str, check: bool = True) -> subprocess.CompletedProcess:
        p = subprocess.run(
            [str(self.path), *args],
            cwd=self.cwd,
            capture_output=True,
            text=True,
            timeout=600,
        )
        if check and p.returncode != 0:
            raise AssertionError(f"snakephase {' '.join(args)} failed ({p.returncode}): {p.stderr}")
        return p


@pytest.fixture
def cli(tmp_path: pathlib.Path) -> Cli:
    path = binary()
    if not path.exists():
        pytest.fail(f"no snakephase binary at {path}: build it (cargo build) or set SNAKEPHASE_BIN")
    return Cli(path, tmp_path)
