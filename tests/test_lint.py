"""ruff (E, F, W, B, I at 120 columns; ``[tool.ruff]`` in pyproject.toml) finds nothing
in the package, the tests, the benchmarks and the docs' scripts."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_finds_nothing():
    pytest.importorskip("ruff", reason="ruff is in the [test] extra")
    r = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", "workbench", "tests", "benchmarks",
                        "docs"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-2000:]
