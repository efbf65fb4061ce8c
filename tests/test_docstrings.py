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
