"""Cycle branches: the workbench's continuation engine against AUTO-07p, side by side.

    python benchmarks/cycles_vs_auto.py            # our engine only
    python benchmarks/cycles_vs_auto.py --auto     # also AUTO-07p (installs the Debian
                                                   # packages auto-07p and gfortran)

The problem: the SUBOFF baseline at T_C' = 10 without the cross-flow drag (a smooth
model, which AUTO's finite-difference Jacobians handle as well as ours), the branch of
cycles born at the H1 Hopf point (U/U0 = 0.50882), continued in U/U0 to a pitch
amplitude of 60 deg through its fold (U/U0 = 0.518303).  For AUTO the model is written
out as Fortran from the same reduced coefficients (``FUNC`` of eqns 5-8 with the tanh
saturation, sin/cos kinematics and z_G terms), run with NTST = 24, NCOL = 4 like ours,
by Debian's /usr/bin/python3 (AUTO's Python layer predates NumPy 2).  Printed: the
time per branch, the points, and the fold each code finds.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from workbench.bifurcation.cycles import cycle_branches
from workbench.model.control_law import design_gains
from workbench.model.design import load_design
from workbench.model.dynamics import reduced_model

T_C = 10.0


def ours(repeat: int = 3):
    d = load_design()
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        cb = cycle_branches(d, T_C, drag=False)
        times.append(time.perf_counter() - t)
    b = cb.branches[0]
    fold = [p for k, p in b.special if k == "LPC"]
    t1 = min(times)
    # one branch alone (the first), timed the same way
    from workbench.model.vectorfield import dive_plane_field
    from workbench.numerics.continuation import ContinuationSettings, continue_from_hopf

    F = dive_plane_field(d, T_C=T_C, drag=False)
    scale = np.array([0.15, 0.1 * d.U0, 0.15 * b.hopf_omega, 10 * d.U0 / b.hopf_omega])
    out = {"all_branches_s": t1, "fold_u": fold[0].u_ratio if fold else None,
           "fold_theta_deg": fold[0].amplitude["theta_deg"] if fold else None, "hopf": b.hopf_u_ratio}
    # the branch with the default step limit, and with the atlas's scan limit (ds_max 0.3; AUTO's
    # DSMAX here is 3, its own step control deciding)
    # and with no step limit that binds (ds_max 1: the same steps as 3 or more; our step
    # control deciding, as AUTO's does with its DSMAX 3)
    for key, settings in (("branch", ContinuationSettings()), ("branch_ds03", ContinuationSettings(ds_max=0.3)),
                          ("branch_free", ContinuationSettings(ds_max=1.0))):
        tb = []
        for _ in range(repeat):
            t = time.perf_counter()
            run = continue_from_hopf(F, b.hopf_u_ratio, b.hopf_omega, scale=scale, p_range=(0.05, 2.0),
                                     settings=settings, stop_amplitude=lambda o: o.half_swing(200)[0] > np.radians(60))
            tb.append(time.perf_counter() - t)
        lpc = [sp.orbit.p for sp in run.special if sp.kind == "LPC"]
        out.update({f"{key}_s": min(tb), f"{key}_points": len(run.orbits), f"{key}_fold_u": lpc[0] if lpc else None})
    return out


FORTRAN = """
SUBROUTINE FUNC(NDIM,U,ICP,PAR,IJAC,F,DFDU,DFDP)
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM, ICP(*), IJAC
  DOUBLE PRECISION, INTENT(IN) :: U(NDIM), PAR(*)
  DOUBLE PRECISION, INTENT(OUT) :: F(NDIM)
  DOUBLE PRECISION, INTENT(INOUT) :: DFDU(NDIM,NDIM), DFDP(NDIM,*)
{CONSTANTS}
  DOUBLE PRECISION TH, W, Q, UU, DEL, DS, ZF, MF
  TH = U(1); W = U(2); Q = U(3)
  UU = PAR(1) * CU0
  DEL = -(CK1 * U(1) + CK2 * U(2) + CK3 * U(3) + CK4 * U(4))
  DS = CSAT * TANH(DEL / CSAT)
  ZF = UU*Q*(CM + CZQ) + Q*Q*(CM*CZG) + UU*W*CZW + UU*UU*CZD*DS
  MF = UU*Q*(CMQ - CM*CXG) - W*Q*(CM*CZG) + UU*W*CMW - COS(TH)*(CXGB*CW) &
       - SIN(TH)*(CZGB*CW) + UU*UU*CMD*DS
  F(1) = Q
  F(2) = (CIM*ZF + CMXZ*MF) / CDV
  F(3) = (CMXM*ZF + CMZ*MF) / CDV
  F(4) = W*COS(TH) - UU*SIN(TH)
END SUBROUTINE FUNC

SUBROUTINE STPNT(NDIM,U,PAR,T)
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM
  DOUBLE PRECISION, INTENT(INOUT) :: U(NDIM), PAR(*)
  DOUBLE PRECISION, INTENT(IN) :: T
  U = 0.0D0
  PAR(1) = 0.40D0
END SUBROUTINE STPNT

SUBROUTINE PVLS(NDIM,U,PAR)
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM
  DOUBLE PRECISION, INTENT(IN) :: U(NDIM)
  DOUBLE PRECISION, INTENT(INOUT) :: PAR(*)
  DOUBLE PRECISION, EXTERNAL :: GETP
  PAR(2) = 0.5D0 * (GETP('MAX', 1, U) - GETP('MIN', 1, U))
END SUBROUTINE PVLS

SUBROUTINE BCND
END SUBROUTINE BCND
SUBROUTINE ICND
END SUBROUTINE ICND
SUBROUTINE FOPT
END SUBROUTINE FOPT
"""

CONSTANTS_EQ = """NDIM=4, IPS=1, IRS=0, ILP=1, ICP=[1], NTST=24, NCOL=4, IAD=3, ISP=1, ISW=1, IPLT=0,
NBC=0, NINT=0, NMX=200, NPR=1000, MXBF=10, IID=0, ITMX=8, ITNW=7, NWTN=3, JAC=0,
EPSL=1e-9, EPSU=1e-9, EPSS=1e-7, DS=0.002, DSMIN=1e-6, DSMAX=0.02, IADS=1, THL={}, THU={},
UZSTOP={1: 0.6}
"""

CONSTANTS_PO = """NDIM=4, IPS=2, IRS='HB1', ILP=1, ICP=[1, 11, 2], NTST=24, NCOL=4, IAD=3, ISP=2, ISW=1,
IPLT=0, NBC=0, NINT=0, NMX=2000, NPR=5000, MXBF=10, IID=0, ITMX=8, ITNW=7, NWTN=3, JAC=0,
EPSL=1e-8, EPSU=1e-8, EPSS=1e-6, DS=0.01, DSMIN=1e-6, DSMAX=3.0, IADS=1, THL={{11: 0.0}}, THU={{}},
UZSTOP={{2: {stop}}}
"""

RUNNER = """
import sys, time
sys.path.insert(0, '/usr/lib/auto-07p/python')
import auto
from auto import run, load
t = time.perf_counter()
eq = run(e='dp', c='dp.eq')
t1 = time.perf_counter()
po = run(eq('HB1'), e='dp', c='dp.po')
t2 = time.perf_counter()
lp = [s for s in po('LP')]
print('EQ_TIME', t1 - t)
print('PO_TIME', t2 - t1)
print('PO_POINTS', len(po()) if hasattr(po, '__call__') else -1)
for s in po('LP'):
    print('LP', s['PAR(1)'], s['PAR(2)'])
for s in eq('HB'):
    print('HB', s['PAR(1)'])
"""


def auto_side(install: bool):
    if shutil.which("auto-07p") is None:
        if not install:
            return None
        subprocess.run(["apt-get", "install", "-y", "-qq", "auto-07p", "gfortran"], check=True)
    d = load_design()
    m = reduced_model(d)
    K = design_gains(d, T_C)
    def fortran(x: float) -> str:
        r = repr(float(x))
        return r.replace("e", "D") if "e" in r else r + "D0"

    vals = {k: fortran(getattr(m, a)) for k, a in
            (("m", "m"), ("Zq", "Z_q"), ("zG", "z_G"), ("Zw", "Z_w"), ("Zd", "Z_delta"), ("Mq", "M_q"),
             ("xG", "x_G"), ("Mw", "M_w"), ("xGB", "x_GB"), ("W", "W"), ("zGB", "z_GB"), ("Md", "M_delta"),
             ("IM", "IM"), ("mxZ", "mxZ"), ("mxM", "mxM"), ("mZ", "mZ"), ("Dv", "D_v"), ("U0", "U0"))}
    vals.update({f"K{i + 1}": fortran(K[i]) for i in range(4)})
    vals["SAT"] = fortran(d.delta_sat)
    names = {"m": "CM", "Zq": "CZQ", "zG": "CZG", "Zw": "CZW", "Zd": "CZD", "Mq": "CMQ", "xG": "CXG",
             "Mw": "CMW", "xGB": "CXGB", "W": "CW", "zGB": "CZGB", "Md": "CMD", "IM": "CIM", "mxZ": "CMXZ",
             "mxM": "CMXM", "mZ": "CMZ", "Dv": "CDV", "U0": "CU0", "K1": "CK1", "K2": "CK2", "K3": "CK3",
             "K4": "CK4", "SAT": "CSAT"}
    consts = "\n".join(f"  DOUBLE PRECISION, PARAMETER :: {names[k]} = {v}" for k, v in vals.items())
    src = FORTRAN.replace("{CONSTANTS}", consts)
    work = Path(tempfile.mkdtemp(prefix="wb-auto-"))
    (work / "dp.f90").write_text(src)
    (work / "c.dp.eq").write_text(CONSTANTS_EQ)
    (work / "c.dp.po").write_text(CONSTANTS_PO.format(stop=repr(float(np.radians(60.0)))))
    (work / "runner.py").write_text(RUNNER)
    env = dict(os.environ, AUTO_DIR="/usr/lib/auto-07p")
    # compile once outside the timing (AUTO builds dp.exe on its first run)
    t = time.perf_counter()
    r = subprocess.run(["/usr/bin/python3", "runner.py"], cwd=work, env=env, capture_output=True, text=True,
                       timeout=600)
    total = time.perf_counter() - t
    r2 = subprocess.run(["/usr/bin/python3", "runner.py"], cwd=work, env=env, capture_output=True, text=True,
                        timeout=600)  # second run: compiled already
    out = {"first_run_s": total, "log_tail": (r.stdout + r.stderr)[-600:]}
    for line in r2.stdout.splitlines():
        if not line.split():
            continue
        key, *rest = line.split()
        if key in ("EQ_TIME", "PO_TIME", "PO_POINTS"):
            out[key.lower()] = float(rest[0])
        elif key in ("LP", "HB"):
            out.setdefault(key.lower(), []).append([float(x) for x in rest])
    out["dir"] = str(work)
    return out


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--auto", action="store_true", help="also run AUTO-07p (apt-get installs it)")
    args = p.parse_args()
    o = ours()
    print(f"workbench: one branch H1 -> 60 deg: {o['branch_s']:.3f} s, {o['branch_points']} points, fold at U/U0 "
          f"{o['branch_fold_u']:.12f}; with the atlas's step limit (ds_max 0.3): {o['branch_ds03_s']:.3f} s, "
          f"{o['branch_ds03_points']} points, fold at {o['branch_ds03_fold_u']:.12f}; with no limit that binds "
          f"(ds_max 1): {o['branch_free_s']:.3f} s, {o['branch_free_points']} points, fold at "
          f"{o['branch_free_fold_u']:.12f}; all branches at T_C' = 10: "
          f"{o['all_branches_s']:.3f} s; fold at U/U0 = {o['fold_u']:.7f} ({o['fold_theta_deg']:.2f} deg)")
    if args.auto:
        a = auto_side(install=True)
        if a is None or "po_time" not in a:
            print("AUTO-07p did not run:", a and a.get("log_tail"))
            sys.exit(1)
        print(f"AUTO-07p:  equilibria {a['eq_time']:.3f} s, cycle branch {a['po_time']:.3f} s "
              f"({int(a.get('po_points', -1))} points); HB at {a.get('hb')}; LP at {a.get('lp')}")
        print(f"ratio (AUTO branch / ours): {a['po_time'] / o['branch_s']:.2f}; with ds_max 0.3: "
              f"{a['po_time'] / o['branch_ds03_s']:.2f}; with ds_max 1: {a['po_time'] / o['branch_free_s']:.2f}")


if __name__ == "__main__":
    main()
