"""The scheduled synthesis's speed (issue 23): ``workbench optimize --schedule`` on the
paper's baseline as a whole process, without (target <= 20 s) and with ``--robust``
(target <= 120 s on 2 cores), and robust fixed gains by the same LMIs (``optimize
--robust``), each with its verification (exact crossings, the decay proof, the rate
certificate, the simulations); and a speed ramp flown alone.

    python benchmarks/schedule_speed.py
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def process(*args: str) -> tuple[float, dict]:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "r.json"
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "workbench", *args, "--json", str(out)], check=True,
                       capture_output=True)
        return time.perf_counter() - t, json.loads(out.read_text())


def main() -> None:
    base = str(ROOT / "designs" / "suboff-baseline.toml")
    for label, extra in (("optimize --schedule", ["--schedule"]), ("optimize --schedule --robust",
                                                                   ["--schedule", "--robust"]),
                         ("optimize --robust (fixed gains)", ["--robust"])):
        t, d = process("optimize", base, *extra)
        v = d["verification"]
        print(f"{label:34s} {t:7.1f} s  {len(d['knots'])} knots  certified {d['certified']}  "
              f"verified {v.get('passed')}  rate {v.get('rate_m_s2')} m/s^2  (in-process {d['elapsed_s']:.1f} s)")
    t, d = process("simulate", str(ROOT / "designs" / "suboff-scheduled.toml"), "--speed-profile",
                   "0.35:2.0:0.05,0.35:0.05", "--duration", "600")
    print(f"{'simulate --speed-profile (778 s)':34s} {t:7.1f} s  {d['outcome']}")


if __name__ == "__main__":
    main()
