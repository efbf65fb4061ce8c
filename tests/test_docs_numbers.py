"""Every number the README and docs state about results is recomputed here (issue 19
item 8): ``docs/docnumbers.py`` computes each one from today's code and the docs carry
it between markers; a value that changed, a marker nobody computes, or a stale
``docs/vehicles.md`` fails this test.  Regenerate with ``python docs/docnumbers.py``."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def docnumbers():
    spec = importlib.util.spec_from_file_location("docnumbers", ROOT / "docs" / "docnumbers.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def values(docnumbers):
    return docnumbers.numbers()


def test_every_number_in_the_readme_and_docs_is_current(docnumbers, values):
    bad = docnumbers.stale(values)
    assert not bad, "stale numbers (run python docs/docnumbers.py):\n" + "\n".join(bad)


def test_every_computed_number_is_used_and_the_readme_carries_them(docnumbers, values):
    used = set()
    for rel in docnumbers.DOCS:
        path = ROOT / rel
        if path.exists():
            used |= {m.group(1) for m in docnumbers.MARKER.finditer(path.read_text(encoding="utf-8"))}
    assert set(values) == used
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(docnumbers.MARKER.findall(readme)) >= 20


def test_a_changed_number_is_caught(docnumbers, values):
    """The check can fail: one value changed in memory is reported, with its file."""
    wrong = dict(values, sweep_p_U0="77 %")
    bad = docnumbers.stale(wrong)
    assert any(line.startswith("README.md: sweep_p_U0:") for line in bad)


def test_the_sweep_claim_is_a_sample_with_its_interval(values):
    """The README states the sampled share with its 95 % interval, not as a bound."""
    lo, hi = (float(x) for x in values["sweep_p_U0_ci"].rstrip(" %").split("-"))
    p = float(values["sweep_p_U0"].rstrip(" %"))
    assert lo < p < hi and hi - lo < 10


def test_vehicles_md_states_every_preset_value_with_its_source(docnumbers):
    text = docnumbers.vehicles_md()
    for words in ("roddy1990", "Table 4", "**assumed**", "M_delta", "healey1993", "+-5 %"):
        assert words in text, words


def test_the_project_cites_only_its_own_docs():
    """Issue 19 item 11: the README, the CLI and docs/json.md cited
    shared/reference/conventions.md, which a clone does not have."""
    for path in [ROOT / "README.md", *(ROOT / "docs").glob("*.md"), *(ROOT / "workbench").rglob("*.py")]:
        assert "shared/reference" not in path.read_text(encoding="utf-8"), path
    for name in ("conventions.md", "vehicles.md", "json.md"):
        assert (ROOT / "docs" / name).is_file()
