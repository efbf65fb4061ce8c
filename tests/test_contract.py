"""The JSON every command writes on the shipped designs is the JSON it wrote before
issue 21 moved the code (``tests/contract/golden.json``; see ``tests/contract/commands.py``)."""

from __future__ import annotations

import json

import pytest

from contract.commands import GOLDEN, ROOT, cases, differences, fingerprint, run

WANT = json.loads(GOLDEN.read_text())


@pytest.mark.parametrize("stem, argv", cases(), ids=[stem for stem, _ in cases()])
def test_the_json_contract_is_what_it_was_before_the_layout_step(stem, argv, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    out = tmp_path / "out.json"
    assert run(argv, out) == 0
    got = fingerprint(json.loads(out.read_text()))
    diffs = differences(got, WANT[stem], stem)
    assert not diffs, "\n".join(diffs[:20])


def test_the_contract_comparison_can_fail():
    """One changed digit, one renamed key, one shortened list: each is a difference."""
    want = WANT["suboff-baseline.crossings"]
    changed = json.loads(json.dumps(want))
    changed["design"]["U0"] = 2.7003
    assert differences(changed, want)
    renamed = json.loads(json.dumps(want))
    renamed["design"]["U_0"] = renamed["design"].pop("U0")
    assert differences(renamed, want)
    assert differences(fingerprint(list(range(60))), fingerprint(list(range(59))))
    assert not differences(want, want)
    added = json.loads(json.dumps(want))
    added["design"]["new_key"] = 1.0  # an extension: the contract allows added keys
    assert not differences(added, want)
