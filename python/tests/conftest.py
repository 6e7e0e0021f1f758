"""Shared helpers: the CLI binary beside the package, run from the repository root so
that the bundled scenarios and studies resolve as they do for people."""

from __future__ import annotations

import csv
import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def cli_path() -> Path:
    """target/release/dicycle (or $DICYCLE_BIN, or under $CARGO_TARGET_DIR)."""
    if "DICYCLE_BIN" in os.environ:
        return Path(os.environ["DICYCLE_BIN"])
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target / "release" / "dicycle"


def cli(*args: str) -> subprocess.CompletedProcess:
    """Runs the CLI in the repository root; returns the finished process."""
    exe = cli_path()
    if not exe.exists():
        pytest.fail(f"{exe}: build the CLI first (cargo build --release)")
    return subprocess.run(
        [str(exe), *args], cwd=ROOT, capture_output=True, text=True, timeout=600
    )


def cli_json(*args: str) -> dict:
    p = cli(*args, "--format", "json")
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


def cli_error(*args: str) -> tuple[int, str]:
    """The exit status and the message after ``error: `` of a failing command."""
    p = cli(*args)
    assert p.returncode != 0, p.stdout
    line = p.stderr.strip().splitlines()[-1]
    assert line.startswith("error: "), p.stderr
    return p.returncode, line[len("error: "):]


def read_csv(path: Path) -> tuple[list[str], list[list[str]]]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


@pytest.fixture(autouse=True)
def _in_root(monkeypatch):
    """Relative paths (scenarios/, studies/) as the CLI sees them."""
    monkeypatch.chdir(ROOT)
