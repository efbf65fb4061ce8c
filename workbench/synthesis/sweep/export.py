"""A sweep's cases as rows: CSV and pandas."""

from __future__ import annotations

from pathlib import Path

from workbench.errors import InputError
from workbench.synthesis.sweep.spec import SweepSpec

# -- exports --------------------------------------------------------------------------------

def case_rows(spec: SweepSpec, store) -> list[dict]:
    """One flat row per stored case of ``spec`` (for CSV and pandas): key, point, draw,
    the parameters, the multipliers (``x_<coefficient>``), status, lo, hi (U/U0; empty
    where stable to the window's edge), the number of crossings, the bounding crossings'
    kinds and criticality, the region I share and the message of a failed case."""
    cases = spec.cases()
    got = store.get(c.key for c in cases)
    rows = []
    for c in cases:
        if c.key not in got:
            continue
        res = got[c.key][1]
        row = {"key": c.key, "point": c.point, "draw": c.draw}
        row.update({k: v for k, v in c.params})
        row.update({f"x_{k}": v for k, v in c.multipliers})
        row.update({"status": res.get("status"), "lo": res.get("lo"), "hi": res.get("hi"),
                    "n_crossings": len(res.get("crossings", []))})
        b = res.get("bounding") or {}
        for side in ("lo", "hi"):
            e = b.get(side) or {}
            row[f"{side}_kind"] = e.get("kind")
            row[f"{side}_criticality"] = e.get("criticality")
        row["region_I_fraction"] = (res.get("region") or {}).get("region_I_fraction")
        row["message"] = res.get("message")
        rows.append(row)
    return rows


def to_pandas(spec: SweepSpec, store):
    """The stored cases of ``spec`` as a pandas DataFrame (see :func:`case_rows`)."""
    try:
        import pandas as pd
    except ImportError:
        raise InputError("needs pandas: pip install pandas", key="pandas") from None
    return pd.DataFrame(case_rows(spec, store))


def write_csv(rows: list[dict], path) -> None:
    """The rows of :func:`case_rows` as CSV (written atomically: a whole file or none)."""
    import csv
    import io

    from workbench._atomic import atomic_write

    cols: list[str] = []
    for r in rows:
        cols += [k for k in r if k not in cols]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in cols})
    atomic_write(Path(path), lambda tmp: Path(tmp).write_text(buf.getvalue(), encoding="utf-8"))
