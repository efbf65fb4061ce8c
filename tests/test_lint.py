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


#: The size limits of issue 21: a module one person can hold, a function one screen.
MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 80
#: Tables, not logic: the argument parser lists every command's options.
LONG_TABLES = {("workbench/presentation/cli/parser.py", "_parser")}


def _code_lines(fn) -> int:
    """Lines of a function's body, its docstring excluded."""
    import ast

    body = fn.body
    if isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) and isinstance(
            body[0].value.value, str):
        if len(body) == 1:
            return 0
        body = body[1:]
    return fn.end_lineno - body[0].lineno + 1


def sizes(root: Path) -> list[str]:
    """Every module over MAX_MODULE_LINES lines and function over MAX_FUNCTION_LINES
    code lines under ``root``."""
    import ast

    found = []
    for p in sorted(root.rglob("*.py")):
        rel = p.relative_to(root.parent).as_posix()
        src = p.read_text()
        if len(src.splitlines()) > MAX_MODULE_LINES:
            found.append(f"{rel}: {len(src.splitlines())} lines")
        for node in ast.walk(ast.parse(src)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and (rel, node.name) not in LONG_TABLES:
                n = _code_lines(node)
                if n > MAX_FUNCTION_LINES:
                    found.append(f"{rel}:{node.lineno} {node.name}: {n} lines")
    return found


def test_no_module_or_function_is_too_long():
    assert sizes(ROOT / "workbench") == []


def test_the_size_check_can_fail(tmp_path):
    pkg = tmp_path / "workbench"
    pkg.mkdir()
    body = "\n".join(f"    x{i} = {i}" for i in range(MAX_FUNCTION_LINES + 1))
    (pkg / "long.py").write_text(f'def f():\n    """Doc."""\n{body}\n\n\ndef g():\n    """Doc."""\n    return 1\n')
    (pkg / "big.py").write_text("x = 1\n" * (MAX_MODULE_LINES + 1))
    assert sizes(pkg) == ["workbench/big.py: 601 lines", "workbench/long.py:1 f: 81 lines"]
