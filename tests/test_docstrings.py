"""Every function and class of the public API documents itself and every parameter
(in the spirit of python-control's ``docstrings_test.py``), with units in the text."""

from __future__ import annotations

import inspect

import pytest

import workbench

PUBLIC = [n for n in workbench.__all__ if not n.startswith("__")]


@pytest.mark.parametrize("name", PUBLIC)
def test_public_object_documents_every_parameter(name):
    obj = getattr(workbench, name)
    doc = inspect.getdoc(obj) or ""
    assert doc.strip(), f"{name} has no docstring"
    if inspect.isclass(obj):
        if hasattr(obj, "__dataclass_fields__"):
            return  # a result or data class: its attributes are its documentation
        f = obj.__init__
    else:
        f = obj
    params = [p for p in inspect.signature(f).parameters if p != "self" and not p.startswith("_")]
    text = doc + (inspect.getdoc(f) or "")
    missing = [p for p in params if p not in text]
    assert not missing, f"{name}: parameters not documented: {', '.join(missing)}"


def test_every_public_name_resolves_lazily():
    """``import workbench`` stays light: the names resolve on first use."""
    import subprocess
    import sys

    code = "import sys, workbench; print('matplotlib' in sys.modules, 'scipy.integrate' in sys.modules)"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.stdout.split() == ["False", "False"], r.stdout + r.stderr
    for name in PUBLIC:
        assert getattr(workbench, name) is not None


# -- numpydoc sections on every module's public functions and classes ------------------

import ast  # noqa: E402
import importlib  # noqa: E402
from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _modules() -> list[str]:
    out = []
    for p in sorted((ROOT / "workbench").rglob("*.py")):
        parts = list(p.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        name = ".".join(parts)
        if name.split(".")[1:2] in (["analysis"], ["vehicles"], ["__main__"]):
            continue  # the old paths (aliases) and the entry point
        if (ast.get_docstring(ast.parse(p.read_text())) or "").startswith("Moved"):
            continue
        out.append(name)
    return out


def _public() -> list[str]:
    names = []
    for m in _modules():
        mod = importlib.import_module(m)
        for n in getattr(mod, "__all__", []):
            obj = getattr(mod, n, None)
            if (inspect.isfunction(obj) or inspect.isclass(obj)) and getattr(obj, "__module__", None) == m:
                names.append(f"{m}.{n}")
    return names


def numpydoc_problems(obj) -> list[str]:
    """What a numpydoc reader misses in ``obj``'s docstring: parameters not in its
    Parameters section, parameters without a description, a function without Returns."""
    from numpydoc.docscrape import ClassDoc, FunctionDoc

    if inspect.isclass(obj):
        if hasattr(obj, "__dataclass_fields__") or getattr(obj, "_is_protocol", False):
            return []  # a value's attributes are its documentation; a protocol's methods its own
        if obj.__init__ is object.__init__:
            return []
        func, doc = inspect.unwrap(obj.__init__), ClassDoc(obj)
    else:
        func = inspect.unwrap(obj)
        doc = FunctionDoc(func)
    params = [p for p in inspect.signature(func).parameters.values() if p.name not in ("self", "cls")
              and not p.name.startswith("_")]
    documented = {}
    for item in doc["Parameters"] + doc["Other Parameters"]:
        for name in item.name.split(","):
            documented[name.strip().lstrip("*")] = " ".join(item.desc).strip()
    out = [f"parameter {p.name!r} is not in Parameters" for p in params if p.name not in documented]
    out += [f"parameter {n!r} has no description" for n, d in documented.items() if not d
            and n in {p.name for p in params}]
    if inspect.isfunction(obj) and not (doc["Returns"] or doc["Yields"]):
        out.append("no Returns section")
    return out


PUBLIC_ALL = _public()


@pytest.mark.parametrize("name", PUBLIC_ALL)
def test_numpydoc_parameters_and_returns(name):
    pytest.importorskip("numpydoc", reason="numpydoc is in the [test] extra")
    module, _, attr = name.rpartition(".")
    problems = numpydoc_problems(getattr(importlib.import_module(module), attr))
    assert not problems, f"{name}: " + "; ".join(problems)


def test_the_numpydoc_check_can_fail():
    """A function with an undocumented parameter and no Returns is caught."""
    pytest.importorskip("numpydoc")

    def f(design, T_C):
        """Something.

        Parameters
        ----------
        design : Design
        """

    problems = numpydoc_problems(f)
    assert "parameter 'T_C' is not in Parameters" in problems
    assert "parameter 'design' has no description" in problems and "no Returns section" in problems
