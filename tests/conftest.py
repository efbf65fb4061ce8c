"""Shared fixtures: designs, random designs, an in-process CLI runner."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

# reports state their date: one fixed date for the whole run, so two reports built
# either side of midnight still have the same bytes (the reproducible-builds convention)
os.environ.setdefault("SOURCE_DATE_EPOCH", "1797292800")  # 2026-12-15

from workbench.model.control_law import CONTROLLABILITY_LIMIT, controllability_condition
from workbench.model.design import load_design
from workbench.model.dynamics import reduced_model

ROOT = Path(__file__).resolve().parents[1]

#: Hypothesis example counts are multiplied by this: 1 in the suite, 20 for the fuzz
#: campaign run by hand (``WORKBENCH_FUZZ_SCALE=20 python -m pytest tests/test_fuzz.py
#: tests/test_api_checks.py tests/test_oracle.py tests/test_design.py``).
FUZZ_SCALE = int(os.environ.get("WORKBENCH_FUZZ_SCALE", "1"))


def examples(n: int) -> int:
    """``n`` hypothesis examples, times :data:`FUZZ_SCALE`."""
    return n * FUZZ_SCALE
DESIGNS = ROOT / "designs"


@pytest.fixture
def baseline():
    return load_design()


def random_designs(n: int, seed: int = 20261213):
    """n controllable random designs over the ranges the issue names (both presets)."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        d = load_design(None, [
            f"vehicle={'suboff' if len(out) % 2 == 0 else 'npsauv'}",
            f"U0={rng.uniform(0.5, 5.0)!r}", f"z_GB={rng.uniform(0.01, 0.2)!r}",
            f"alpha={rng.uniform(0.0, 1.0)!r}", f"T_C={rng.uniform(0.5, 30.0)!r}"])
        if controllability_condition(reduced_model(d)) < CONTROLLABILITY_LIMIT / 1e3:
            out.append(d)
    return out


class CLIResult:
    def __init__(self, code, out, err):
        self.code, self.out, self.err = code, out, err

    def json(self):
        return json.loads(self.out)


@pytest.fixture
def cli(capsys):
    """Run ``workbench ARGS`` in-process; returns exit code, stdout, stderr."""
    from workbench.presentation.cli import main

    def run(*args: str) -> CLIResult:
        try:
            code = main([str(a) for a in args])
        except SystemExit as exc:  # argparse
            code = exc.code
        cap = capsys.readouterr()
        return CLIResult(code, cap.out, cap.err)

    return run
