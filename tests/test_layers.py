"""The rooms import only rooms below them (the table in ``docs/architecture.md``).

Every ``import`` in the package is read with :mod:`ast`, at module level and inside
functions.  One kind of upward import is allowed, and only lazily: a result's ``plot``
method (or a function whose name starts with ``plot``) may import
``workbench.presentation.plots`` to draw itself.  The numerical core imports neither
matplotlib nor cvxpy at module level, and cvxpy is imported only in ``synthesis``.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "workbench"
ARCHITECTURE = ROOT / "docs" / "architecture.md"


def layer_table(text: str) -> dict[str, int]:
    """``room -> rank`` from the architecture document's layer table: the rows between
    ``<!-- layers -->`` and ``<!-- /layers -->``, ``| rank | room | ... |``."""
    block = text.split("<!-- layers -->", 1)[1].split("<!-- /layers -->", 1)[0]
    table = {}
    for row in block.splitlines():
        cells = [c.strip() for c in row.strip().strip("|").split("|")]
        if len(cells) >= 2 and cells[0].isdigit():
            for room in re.findall(r"`([\w./]+)`", cells[1]):
                table[room.strip("/").replace("/", ".")] = int(cells[0])
    return table


LAYERS = layer_table(ARCHITECTURE.read_text())
#: the old module paths, kept one release as aliases of the moved modules (issue 21)
COMPAT = ("analysis", "vehicles")


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def room_of(module: str) -> str | None:
    """The room of a ``workbench...`` module: the longest table entry it starts with."""
    name = module.removeprefix("workbench").lstrip(".")
    best = None
    for room in LAYERS:
        if name == room or name.startswith(room + "."):
            if best is None or len(room) > len(best):
                best = room
    return best


def imports(path: Path):
    """(imported module, line, enclosing function name or None) for every import."""
    tree = ast.parse(path.read_text())
    mod = module_name(path)
    package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]

    def visit(node, func):
        for child in ast.iter_child_nodes(node):
            f = child.name if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef) else func
            if isinstance(child, ast.Import):
                for a in child.names:
                    yield a.name, child.lineno, func
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")[: len(package.split(".")) - child.level + 1]
                    target = ".".join(base + ([child.module] if child.module else []))
                else:
                    target = child.module or ""
                for a in child.names:  # "from room import module" imports that module
                    yield (f"{target}.{a.name}" if _is_module(f"{target}.{a.name}") else target), child.lineno, func
            yield from visit(child, f)

    yield from visit(tree, None)


def _is_module(name: str) -> bool:
    rel = Path(*name.split("."))
    return (ROOT / rel).with_suffix(".py").exists() or (ROOT / rel / "__init__.py").exists()


def _allowed_upward(target: str, func: str | None) -> bool:
    return target == "workbench.presentation.plots" and func is not None and func.startswith("plot")


def violations(path: Path) -> list[str]:
    mod = module_name(path)
    own = room_of(mod)
    out = []
    for target, line, func in imports(path):
        where = f"{path.relative_to(ROOT)}:{line}"
        if target.split(".")[0] in ("matplotlib", "cvxpy") and own not in (None, "presentation"):
            if target.startswith("cvxpy") and own == "synthesis" and func is not None:
                continue
            if target.startswith("matplotlib") and func is not None and func.startswith("plot"):
                continue
            out.append(f"{where}: the numerical room {own!r} imports {target}")
        if not target.startswith("workbench"):
            continue
        theirs = room_of(target)
        if theirs is None or own is None or theirs == own or LAYERS[theirs] == LAYERS[own] == 0:
            continue  # the ground floor's modules may import each other (errors, mostly)
        if LAYERS[theirs] >= LAYERS[own] and not _allowed_upward(target, func):
            out.append(f"{where}: {own!r} (layer {LAYERS[own]}) imports {target} "
                       f"({theirs!r}, layer {LAYERS[theirs]})")
    return out


def is_alias(path: Path) -> bool:
    """An old module path kept for one release: its docstring starts with "Moved"."""
    doc = ast.get_docstring(ast.parse(path.read_text())) or ""
    return doc.startswith("Moved")


MODULES = sorted(p for p in PACKAGE.rglob("*.py")
                 if module_name(p).split(".")[1:2] not in ([c] for c in COMPAT)
                 and module_name(p) != "workbench" and not is_alias(p))


def test_the_layer_table_names_every_room_and_every_module_has_one():
    rooms = {p.name for p in PACKAGE.iterdir() if p.is_dir() and (p / "__init__.py").exists()} - set(COMPAT)
    assert rooms <= set(LAYERS), f"rooms missing from docs/architecture.md: {sorted(rooms - set(LAYERS))}"
    homeless = [module_name(p) for p in MODULES if room_of(module_name(p)) is None]
    assert not homeless, f"modules in no room of the layer table: {homeless}"


@pytest.mark.parametrize("path", MODULES, ids=[module_name(p) for p in MODULES])
def test_a_module_imports_only_rooms_below_its_own(path):
    bad = violations(path)
    assert not bad, "\n".join(bad)


def test_the_layering_test_can_fail(tmp_path, monkeypatch):
    """A linear module that imports the bifurcation room, or matplotlib, is caught."""
    fake = PACKAGE / "linear" / "_layer_probe.py"
    monkeypatch.setattr(Path, "read_text", lambda self, *a, **k: (
        "from workbench.bifurcation.normal_form import normal_forms\nimport matplotlib.pyplot\n"
        if self == fake else Path.read_bytes(self).decode()))
    bad = violations(fake)
    assert len(bad) == 2 and "'bifurcation'" in bad[0] and "matplotlib" in bad[1], bad
