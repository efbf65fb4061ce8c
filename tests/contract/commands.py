"""The CLI's JSON contract on the shipped designs: the commands and the capture.

Issue 21 moved code between modules without changing what any command writes.  This
file names the commands whose JSON is compared (``tests/test_contract.py``) against
``tests/contract/golden.json``, which were written by the code before the move::

    python tests/contract/commands.py --out DIR      # rewrite golden.json (by hand only)
    python tests/contract/commands.py --check DIR    # the full JSON, byte for byte

``golden.json`` keeps each command's JSON with its long number lists fingerprinted
(length, sums, ends, a strided sample); the test compares those to ``RTOL`` (the suite
also runs under another BLAS kernel), the by-hand ``--check`` byte for byte.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = Path(__file__).resolve().parent / "golden.json"
DESIGNS = sorted(p.name for p in (ROOT / "designs").glob("*.toml"))

#: (name, argv after the design file); every shipped design runs the fast commands
FAST = [("crossings", ["crossings", "{design}"]), ("eig", ["eig", "{design}", "--u-ratio", "0.8"]),
        ("map", ["map", "{design}", "--regions"])]
#: the slower commands, on the default design and one more controller type each
SLOW = [
    ("suboff-baseline.toml", "simulate", ["simulate", "{design}", "--u-ratio", "0.9", "--duration", "300"]),
    ("suboff-integral.toml", "simulate", ["simulate", "{design}", "--u-ratio", "0.9", "--duration", "300"]),
    ("suboff-baseline.toml", "cycles", ["cycles", "{design}", "--max-amplitude", "20"]),
    ("suboff-baseline.toml", "tolerance", ["tolerance", "{design}", "--speeds", "3", "--duration", "300"]),
    ("suboff-lqr.toml", "tolerance", ["tolerance", "{design}", "--speeds", "2", "--duration", "300"]),
    ("suboff-baseline.toml", "map-family", ["map", "{design}", "--family", "alpha=0.25,0.5"]),
    ("suboff-baseline.toml", "study", ["study", "planes", "{design}"]),
]
KEYS = ("keys", ["keys"])


def _fill(argv: list[str], design: str) -> list[str]:
    return [f"designs/{design}" if a == "{design}" else a for a in argv]


def cases() -> list[tuple[str, list[str]]]:
    """Every compared command: (golden file stem, argv without ``--json``), run from the checkout."""
    out = []
    for design in DESIGNS:
        for name, argv in FAST:
            out.append((f"{Path(design).stem}.{name}", _fill(argv, design)))
    for design, name, argv in SLOW:
        out.append((f"{Path(design).stem}.{name}", _fill(argv, design)))
    out.append(("keys", list(KEYS[1])))
    return out


def run(argv: list[str], path: Path) -> int:
    """Run one command with ``--json path``; returns the exit status."""
    from workbench.presentation.cli import main

    return main([*argv, "--json", str(path)])


#: Between OpenBLAS kernels (the suite runs under two) a pitchfork's a3 and an l1 within
#: reach of a Bogdanov-Takens point move by 1e-6 relative, a simulation's amplitudes by
#: 1e-8 and eigenvector entries of 1e-10 change sign; a misplaced line moves far more.
RTOL, ATOL = 1e-4, 1e-8
#: a list of numbers longer than this is kept as its fingerprint, not number by number
LONG = 48


def fingerprint(value):
    """The JSON ``value`` with every long list of numbers replaced by its length, sums,
    ends and a strided sample (so a map's 10^5 numbers fit in a small golden file)."""
    if isinstance(value, dict):
        return {k: fingerprint(v) for k, v in value.items()}
    if isinstance(value, list):
        numbers = [v for v in value if isinstance(v, (int, float)) and not isinstance(v, bool)]
        if len(value) > LONG and len(numbers) == len(value):
            step = max(1, len(value) // 16)
            return {"fingerprint_of": len(value), "sum": sum(numbers), "abs_sum": sum(map(abs, numbers)),
                    "ends": numbers[:4] + numbers[-4:], "sample": numbers[::step]}
        items = [fingerprint(v) for v in value]
        if len(items) > LONG:
            step = max(1, len(items) // 16)
            return {"fingerprint_of": len(items), "ends": items[:4] + items[-4:], "sample": items[::step]}
        return items
    return value


def differences(got, want, where: str = "", rtol: float = RTOL) -> list[str]:
    """Where two fingerprints differ: keys, lengths, strings exactly; numbers to ``rtol``
    (a sum to ``rtol`` times its list's absolute sum).  A key ``got`` has beyond
    ``want``'s is an extension, which the contract allows (keys are only ever added);
    a missing or renamed one is a difference."""
    if isinstance(want, dict):
        if not isinstance(got, dict) or not set(want) <= set(got):
            return [f"{where}: keys {sorted(got) if isinstance(got, dict) else got!r} != {sorted(want)}"]
        out = []
        for k in want:
            if k == "sum" and "abs_sum" in want:
                scale = rtol * max(abs(want["abs_sum"]), 1e-300)
                if not abs(got[k] - want[k]) <= scale:
                    out.append(f"{where}.sum: {got[k]!r} != {want[k]!r}")
                continue
            out += differences(got[k], want[k], f"{where}.{k}", rtol)
        return out
    if isinstance(want, list):
        if not isinstance(got, list) or len(got) != len(want):
            return [f"{where}: length {len(got) if isinstance(got, list) else got!r} != {len(want)}"]
        pairs = enumerate(zip(got, want, strict=True))
        return [d for i, (g, w) in pairs for d in differences(g, w, f"{where}[{i}]", rtol)]
    if isinstance(want, float) and isinstance(got, (int, float)) and not isinstance(got, bool):
        return [] if math.isclose(got, want, rel_tol=rtol, abs_tol=ATOL) else [f"{where}: {got!r} != {want!r}"]
    return [] if got == want and type(got) is type(want) else [f"{where}: {got!r} != {want!r}"]


def main(argv: list[str]) -> int:
    """``commands.py [--out DIR] [--check DIR] [NAME ...]``: write the golden fingerprints
    (and, with ``--out``, the full JSON), or compare the full JSON with a directory's."""
    import argparse
    import os
    import tempfile

    p = argparse.ArgumentParser()
    p.add_argument("--out", type=Path, help="keep the full JSON of every command here")
    p.add_argument("--check", type=Path, help="compare the full JSON with this directory's, byte for byte")
    p.add_argument("only", nargs="*")
    args = p.parse_args(argv)
    sys.path.insert(0, str(ROOT))  # the tree this file is in, not the installed one
    os.chdir(ROOT)  # design paths in the JSON are relative to the checkout
    bad, prints = 0, {}
    with tempfile.TemporaryDirectory() as tmp:
        out_dir = args.out or Path(tmp)
        out_dir.mkdir(parents=True, exist_ok=True)
        for stem, cmd in cases():
            if args.only and not any(o in stem for o in args.only):
                continue
            out = out_dir / f"{stem}.json"
            status = run(cmd, out)
            if status != 0:
                print(f"{stem}: exit {status}")
                bad += 1
                continue
            if args.check:
                same = (args.check / f"{stem}.json").read_bytes() == out.read_bytes()
                print(f"{stem}: {'same bytes' if same else 'DIFFERS'}")
                bad += not same
            prints[stem] = fingerprint(json.loads(out.read_text()))
    if not args.check and not args.only:
        GOLDEN.write_text(json.dumps(prints, indent=1, sort_keys=True) + "\n")
        print(f"wrote {GOLDEN.relative_to(ROOT)}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
