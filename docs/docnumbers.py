"""Every number the README and the docs state about results, computed from today's code.

The Markdown files carry each such number between markers that do not render,
``<!--n:NAME-->78.25 %<!--/n-->``; this script computes every NAME and either rewrites
the files (``python docs/docnumbers.py``) or checks them (``python docs/docnumbers.py
--check``, exit status 1 and a list of stale values).  ``tests/test_docs_numbers.py``
runs the check, so no number in the docs can go stale: change the code, and the test
fails until the docs are regenerated.  ``docs/vehicles.md`` is written whole from the
preset vehicle files, so it states every value's source as the files do.

Each number says over which points it was taken where it is a smallest, worst or
largest one; the text around each marker says it in words.
"""

from __future__ import annotations

import math
import re
import sys
import tempfile
from functools import cache
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DOCS = ("README.md", "docs/nonlinear.md", "docs/synthesis.md", "docs/architecture.md", "docs/json.md",
        "docs/conventions.md", "docs/scheduling.md")
MARKER = re.compile(r"<!--n:([A-Za-z0-9_]+)-->(.*?)<!--/n-->", re.S)


def _f(x: float, digits: int) -> str:
    return f"{x:.{digits}f}"


# -- the computations, each once -------------------------------------------------------

@cache
def _baseline():
    import workbench as wb

    d = wb.load_design(ROOT / "designs" / "suboff-baseline.toml")
    return d, wb.find_crossings(d)


@cache
def _sweep():
    """The shipped uncertainty sweep (400 Latin-hypercube draws), run into a fresh store."""
    from workbench.synthesis.executors import ProcessExecutor
    from workbench.synthesis.store import SweepStore
    from workbench.synthesis.sweep import load_spec, run_sweep, summarize

    spec = load_spec(ROOT / "designs" / "sweeps" / "suboff-uncertainty.toml")
    with tempfile.TemporaryDirectory() as tmp:
        ex = ProcessExecutor(2)
        try:
            with SweepStore(Path(tmp) / "s.sqlite") as st:
                run = run_sweep(spec, st, ex)
                summary = summarize(spec, st, run=run, executor=ex)
        finally:
            ex.close()
    return summary.to_dict()


@cache
def _controllers():
    import workbench as wb
    from workbench.synthesis.compare import compare

    ds = [wb.load_design(ROOT / "designs" / f) for f in ("suboff-baseline.toml", "suboff-lqr.toml",
                                                        "suboff-integral.toml")]
    return ds, compare(ds, levels=40)


@cache
def _integral_cycles():
    import workbench as wb
    from workbench.bifurcation.cycles import cycle_branches

    d = wb.load_design(ROOT / "designs" / "suboff-integral.toml")
    return cycle_branches(d, max_amplitude_deg=80.0)


@cache
def _folds_tc10():
    import workbench as wb
    from workbench.bifurcation.cycles import cycle_branches

    d = wb.load_design(ROOT / "designs" / "suboff-baseline.toml", ["T_C=10"])
    return cycle_branches(d, drag=False)


@cache
def _atlas():
    import workbench as wb
    from workbench.bifurcation.atlas import fold_atlas

    d = wb.load_design(ROOT / "designs" / "suboff-baseline.toml")
    return fold_atlas(d, scan_levels=(10.0,))  # the same curves as map --folds' six levels, sooner


def _lpc_summary() -> str:
    """The baseline's fold curves in one sentence (docs/nonlinear.md)."""
    atlas = _atlas()

    def fold(c, T):
        (u, a), = c.folds_at_T_C(T)
        return f"{u:.6f}", f"{a:.1f} deg"

    def gh_end(c):
        g = min((p for p in atlas.bmap.codim2 if p.kind == "GH"),
                key=lambda p: min(np.hypot(p.u_ratio - c.u_ratio[i], (p.T_C - c.T_C[i]) / 10) for i in (0, -1)))
        return f"({g.u_ratio:.6f}, {g.T_C:.6f})"

    parts = []
    for c in sorted(atlas.curves, key=lambda c: c.label):
        top = int(np.argmax(c.T_C))
        u10, a10 = fold(c, 10.0)
        u6, a6 = fold(c, 6.0)
        cpc = [s for s in c.special if s[0] == "CPC"]
        if cpc:
            parts.append(f"{c.label} runs from the window's edge at T_C' = {c.T_C[top]:.0f} "
                         f"(U/U0 {c.u_ratio[top]:.3f}) down through the folds at T_C' = 10 (U/U0 {u10}, {a10}) "
                         f"and 6 ({u6}, {a6}) to a cusp of cycles at ({cpc[0][1]:.4f}, {cpc[0][2]:.3f}), "
                         f"turns back and ends at the GH point {gh_end(c)}")
        else:
            parts.append(f"{c.label} runs from the GH point {gh_end(c)} through the folds at T_C' = 6 ({u6}, {a6}) "
                         f"and 10 ({u10}, {a10}) to the window's edge")
    return "; ".join(parts)


@cache
def _optimize():
    import workbench as wb
    from workbench.synthesis.search import default_constraints, optimize

    d = wb.load_design(ROOT / "designs" / "suboff-baseline.toml")
    return optimize(d, default_constraints(d), direct=False).to_dict()


@cache
def _drag_laws():
    """The baseline's H1 cycle at T_C' = 10 (supercritical): simulated amplitude against
    the drag-extended law, the paper's square-root law, and without drag."""
    import workbench as wb
    from workbench.bifurcation.normal_form import normal_forms
    from workbench.timedomain.simulate import simulate

    d = wb.load_design(ROOT / "designs" / "suboff-baseline.toml", ["T_C=10"])
    cs, nfs = normal_forms(d)
    nf = [n for n in nfs if hasattr(n, "l1")][0]
    out = {"ratio_drag": [], "paper_over_sim": []}
    for du in (0.003, 0.005, 0.008):
        u = nf.crossing.u_ratio + du
        R = float(nf.radius(u, drag=True)[0])
        sim = simulate(d, u, K=cs.K, x0=2 * R * np.real(nf.q), duration=3000)
        out["ratio_drag"].append(sim.amplitude["theta_deg"] / nf.amplitudes(R)["theta_deg"])
        out["paper_over_sim"].append(nf.amplitudes(nf.radius(u, drag=False)[0])["theta_deg"]
                                     / sim.amplitude["theta_deg"])
    u = nf.crossing.u_ratio + 0.002
    R = float(nf.radius(u, drag=False)[0])
    sim = simulate(d, u, K=cs.K, x0=2 * R * np.real(nf.q), duration=4000, drag=False)
    out["ratio_nodrag"] = sim.amplitude["theta_deg"] / nf.amplitudes(R)["theta_deg"]
    return out


@cache
def _schedules():
    """The shipped schedule and the LQR across the envelope 0.35-2.0 U0: decay at 0.35 U0
    (1/s) against the requirement, and the rate certificates (ceiling 100 m/s^2)."""
    import workbench as wb
    from workbench.linear.eigen import closed_loop_eigenvalues
    from workbench.model.dynamics import reduced_model
    from workbench.synthesis.rate import rate_certificate

    lqr = wb.load_design(ROOT / "designs" / "suboff-lqr.toml")
    sch = wb.load_design(ROOT / "designs" / "suboff-scheduled.toml")
    rob = wb.load_design(ROOT / "designs" / "suboff-robust.toml")
    env = (0.35, 2.0)
    out = {"lqr_decay": -float(np.max(closed_loop_eigenvalues(lqr, 0.35).real)),
           "robust_decay": -float(np.max(closed_loop_eigenvalues(rob, 0.35).real)),
           "robust_rate": rate_certificate(reduced_model(rob), [1.0], [wb.design_gains(rob)], env, rate_max=100.0),
           "robust_Kq": float(wb.design_gains(rob)[2]), "sched_Kq": float(sch.controller.gains_at_u(1.0)[2]),
           "need": 0.8 * 0.35 * sch.U0 / (sch.T_C * sch.vehicle.L),  # the schedule's requirement
           "lqr_rate": rate_certificate(reduced_model(lqr), [1.0], [wb.design_gains(lqr)], env, rate_max=100.0),
           "sched_rate": rate_certificate(reduced_model(sch), sch.controller.u_ratio, np.array(sch.controller.K), env,
                                          rate_max=100.0),
           "knots": len(sch.controller.u_ratio)}
    return out


@cache
def _sampled_share():
    """20,000 vehicles drawn independently and uniformly in the baseline's box, at U0."""
    import workbench as wb
    from workbench.linear.robust import sampled_share

    return sampled_share(wb.load_design(ROOT / "designs" / "suboff-baseline.toml"), draws=20_000, seed=0)


@cache
def _robust():
    """The robustness proof over Roddy's bands: the paper's baseline and the LQR design."""
    import workbench as wb
    from workbench.linear.robust import robust_interval

    return {name: robust_interval(wb.load_design(ROOT / "designs" / f"{name}.toml"))
            for name in ("suboff-baseline", "suboff-lqr")}


def _secondary(zh) -> dict:
    """suboff-slow's ZH point: its cubic coefficients and the secondary equilibria's Hopf curves."""
    import workbench as wb
    from workbench.bifurcation.atlas import _default_levels
    from workbench.bifurcation.secondary import secondary_hopf_curves
    from workbench.bifurcation.secondary_scan import scan_level, secondary_levels, settle_scan

    d = wb.load_design(ROOT / "designs" / "suboff-slow.toml")
    c = zh.unfolding.coefficients
    hs = secondary_hopf_curves(d, [zh], (tuple(d.u_ratio_range), tuple(d.T_C_range)))
    gh = [(h.label, sp) for h in hs for sp in h.special]
    z = np.concatenate([np.abs(h.z) for h in hs])
    window = (tuple(d.u_ratio_range), tuple(d.T_C_range))
    brs, new = settle_scan(d, [b for T in secondary_levels(_default_levels(d), [zh], window)
                               for b in scan_level(d, T, window)], hs, window)
    hopf = [h for b in brs for h in b.hopf]
    on = sorted({h["curve"] for h in hopf if h["curve"]})
    scan = (f"{len(brs)} branches at {len({b.T_C for b in brs})} levels, {len(hopf)} Hopf points, "
            + (f"each on {' or '.join(on)}" if not new and all(h["curve"] for h in hopf) else
               f"{sum(h['curve'] not in ('Hs1', 'Hs2') for h in hopf)} of them on no curve from the ZH point"))
    return {"slow_sec_scan": scan, "slow_gh_curve": _gh_curve(d, hs, window), "slow_gh_none": _gh_none(d, hs, window),
            "slow_zh_cubic": f"g300 = {c['g300']:.3e}, Re g210 = {c['g210']:.3e}",
            "slow_zh_slope": f"{c['secondary_hopf_slope']:.2g}",
            "slow_hs_du": f"{max(np.max(np.abs(h.u_ratio - zh.u_ratio)) for h in hs):.1e}",
            "slow_hs_z": f"{z.min():.2g} m to {z.max():.2g} m",
            "slow_hs_gh": "; ".join(f"{lab} at ({sp['u_ratio']:.6f}, {sp['T_C']:.4f}), depth offset {sp['z']:.3g} m"
                                    for lab, sp in gh)}


def _gh_curve(d, hs, window) -> str:
    """The fold curve of the secondary equilibria's cycles from Hs1's second GH point
    (suboff-slow), both ways, as the atlas starts and continues it: where it passes
    T_C' 10 (corrected there), and how far it gets (its far end moves with rounding: its
    steps shrink as its cycles go tens of kilometres deep)."""
    from workbench.bifurcation.atlas import _continue_task, _curve
    from workbench.bifurcation.secondary_cycles import gh_start
    from workbench.model.vectorfield import two_parameter_field

    h = hs[0]
    gh = h.special[1]
    ((T, o, sc, start),) = gh_start(d, h.label, h.side, gh, window)
    runs = [_continue_task((d, False, o, T, sc, way, window, 60.0, "fold")) for way in (-1.0, 1.0)]
    c = _curve("LPC", runs, start, False, two_parameter_field(d, drag=False), sc)
    ((u10, th10),) = c.folds_at_T_C(10.0)
    reach = 12.0
    assert c.T_C.max() > reach
    return (f"{h.label}'s GH point at ({gh['u_ratio']:.6f}, {gh['T_C']:.4f}), its equilibrium "
            f"{gh['z'] / 1e3:.2f} km below the ordered depth, starts a curve from the fold at T_C' {T:.3f}; "
            f"it passes T_C' 10 at U/U0 {u10:.6f} with a pitch amplitude of {th10:.2f} deg (the equilibrium "
            f"{np.interp(10.0, h.T_C, h.z) / 1e3:.0f} km deep there) and is followed beyond T_C' {reach:g}")


def _gh_none(d, hs, window) -> str:
    """suboff-slow: the GH points of the Hs curves that start no fold curve, and the cycle
    branch of the secondary equilibrium's Hopf point at the window's largest T_C'."""
    from workbench.bifurcation.secondary import _Defining
    from workbench.bifurcation.secondary_cycles import gh_start, level_starts
    from workbench.bifurcation.secondary_scan import scan_level

    none = [(h.label, sp) for h in hs for sp in h.special if not gh_start(d, h.label, h.side, sp, window)]
    T = window[1][1]
    brs = scan_level(d, T, window)
    _, recs = level_starts(d, T, brs)
    hp = [h for b in brs for h in b.hopf]
    J = _Defining(d)(np.array([h["x"] for h in hp]), np.array([h["u_ratio"] for h in hp]), np.full(len(hp), T))[1]
    slow = max(float(np.min(np.abs(np.linalg.eigvals(j).real))) for j in J)
    where = {"no_convergence": "Newton's method fails at the branch's first step"}
    ends = sorted({where.get(r["end"].split(":")[0], r["end"].split(":")[0]) for r in recs})
    size = "below 1e-12 1/s (rounding)" if slow < 1e-12 else f"{slow:.0e} 1/s or less in size"
    return ("; ".join(f"{lab}'s GH point at ({sp['u_ratio']:.6f}, {sp['T_C']:.4f}), its equilibrium "
                      f"{abs(sp['z']) / 1e3:.0f} km {'below' if sp['z'] > 0 else 'above'} the ordered depth"
                      for lab, sp in none)
            + f", starts none; at T_C' {T:g}, where the secondary equilibria's real eigenvalue nearest zero is "
              f"{size}, {' or '.join(ends)} for each of the {len(recs)} branches")


def _bt_scan(d, bt) -> dict:
    """The secondary equilibria beside the NPS AUV's BT point, and the baseline's."""
    import workbench as wb
    from workbench.bifurcation.secondary_scan import BESIDE, scan_level

    window = (tuple(d.u_ratio_range), tuple(d.T_C_range))
    out = {}
    for s, key in ((-1, "bt_sec_lo"), (1, "bt_sec_hi")):
        brs = scan_level(d, bt.T_C * (1 + s * BESIDE), window)
        n_hopf, n_real = sum(len(b.hopf) + b.unlocated for b in brs), sum(b.real_crossings for b in brs)
        out[key] = (f"T_C' {bt.T_C * (1 + s * BESIDE):.3f}: {n_hopf} Hopf points, "
                    + ("no real eigenvalue through zero" if not n_real else
                       f"one real eigenvalue through zero on each of the {len(brs)} branches" if n_real == len(brs)
                       else f"{n_real} real eigenvalues through zero on {len(brs)} branches"))
    from workbench.bifurcation.atlas_scan import _hopf_points, _scan_branch

    T = bt.T_C * (1 - BESIDE)  # level flight's Hopf curve leaves the point below its T_C'
    hopf = _hopf_points(d, T)
    h = min(hopf, key=lambda c: abs(c[0] - bt.u_ratio))
    rec = _scan_branch(d, T, h, False, 60.0, others=tuple(c[0] for c in hopf))[2]
    out["bt_hopf_slow"] = f"{h[1]:.1e} rad/s (a period of {2 * np.pi / h[1] / 86400:.1f} days)"
    how = ("before Newton's method fails" if rec["end"].startswith("no_convergence") else
           f"where it ends ({rec['end'].split(':')[0]})")
    out["bt_branch"] = (f"reaches a period of {rec['last_period'] / 86400:.0f} days at "
                        f"{rec['last_theta_deg']:.1f} deg of pitch {how}")
    from workbench.bifurcation.secondary_scan import _bt_prediction

    err = {rel: abs(_bt_prediction(d, bt, rel) - 1) for rel in (1e-7, -1e-7, 1e-6, -1e-6)}
    out["bt_reach"] = (f"to {100 * max(err[1e-7], err[-1e-7]):.0f} % at |Delta T_C'| / T_C' = 1e-7, "
                       f"{100 * max(err[1e-6], err[-1e-6]):.0f} % at 1e-6, and off by a factor of "
                       f"{1 / _bt_prediction(d, bt, 1e-5):.1f} at 1e-5")
    base = wb.load_design(ROOT / "designs" / "suboff-baseline.toml")
    bw = (tuple(base.u_ratio_range), tuple(base.T_C_range))
    brs = [b for T in (1.0, 30.0) for b in scan_level(base, T, bw)]
    ends = {b.end.split(":")[0] for b in brs}
    out["base_sec"] = (f"U/U0 {min(b.u_range[0] for b in brs):.4f} to {max(b.pitchfork_u_ratio for b in brs):.4f}, "
                       f"pitch up to {max(b.theta_max_deg for b in brs):.2f} deg, "
                       f"{sum(len(b.hopf) for b in brs)} Hopf points, every branch ending {' or '.join(sorted(ends))}")
    return out


def _hh_slow_torus(d, hh, bmap) -> dict:
    """The slow pair's torus curve beside the HH point ``hh`` of the map ``bmap``: the
    atlas with only that point in the map, the NS curve of the slow pair's cycles (period
    above 10 s)."""
    import dataclasses

    from workbench.bifurcation.atlas import fold_atlas
    from workbench.bifurcation.atlas_scan import _hopf_points

    atlas = fold_atlas(d, dataclasses.replace(bmap, codim2=(hh,)), scan_levels=())
    (ns,) = [c for c in atlas.pd_curves if c.period[0] > 10.0]
    at_hh = 0 if ns.ends[0].startswith("HH") else -1
    k, far = (1, -1) if at_hh == 0 else (-2, 0)
    chord = np.array([ns.u_ratio[k] - hh.u_ratio, ns.T_C[k] - hh.T_C])
    dev = np.linalg.norm(chord / np.linalg.norm(chord) - np.asarray(hh.unfolding.torus_directions[0]))
    res = {r: ", ".join(f"{a:.0f}" for kind, _, _, a in ns.special if kind == r) for r in ("R1", "R2")}
    slow = [h for h in _hopf_points(d, ns.start["fold_T_C"]) if abs(h[1] - hh.omega) < abs(h[1] - hh.omega2)]
    return {"hh_slow_hopf": f"{min(abs(h[0] - hh.u_ratio) for h in slow):.2f}",
            "hh_slow_ns": f"U/U0 {ns.start['fold_u_ratio']:.4f} at T_C' {ns.start['fold_T_C']:.4f}",
            "hh_slow_far": (f"({ns.u_ratio[far]:.4f}, {ns.T_C[far]:.4f}), {ns.theta_deg[far]:.1f} deg"),
            "hh_slow_arrive": f"{10 ** np.ceil(np.log10(dev)):.0e}",  # a bound: the point is the steps
            "hh_slow_res": f"R1 at {res['R1']} deg and R2 at {res['R2']} deg",
            "hh_turns": f"{hh.omega2 / hh.omega:.1f}"}


def _slow_onto() -> dict:
    """suboff-slow's cycle branches at its own T_C' with drag: the two that end where
    their cycle shrinks onto a secondary equilibrium (nonlinear.md)."""
    import workbench as wb
    from workbench.bifurcation.cycles import cycle_branches

    slow = wb.load_design(ROOT / "designs" / "suboff-slow.toml")
    cb = cycle_branches(slow, slow.T_C, drag=True)
    ends = [(b, b.end_equilibrium) for b in cb.branches if b.end_equilibrium is not None]
    us = ", ".join(f"{b.hopf_u_ratio:.4f}" for b, _ in ends)
    at = ", ".join(f"{e['u_ratio']:.6f}" for _, e in ends)
    pitch = max(abs(np.degrees(e["x"][0])) for _, e in ends)
    depth = max(abs(e["x"][3]) for _, e in ends)
    return {"slow_onto_from": us, "slow_onto_at": at, "slow_onto_eq": f"+-{pitch:.1f} deg, +-{depth:.0f} m",
            "slow_onto_T": f"{slow.T_C:g}"}


def numbers() -> dict[str, str]:
    """Every NAME of the docs' markers and its text."""
    from workbench.numerics.statistics import wilson_interval

    n: dict[str, str] = {}
    d, cs = _baseline()
    lo, hi = cs.stable_interval()
    n["iv_lo3"], n["iv_hi3"] = _f(lo, 3), _f(hi, 3)
    n["iv_py"] = f"({lo:.4f}..., {hi:.4f}...)"
    n["upper_pct"] = f"{100 * (hi - 1):.1f} %"

    s = _sweep()
    pt = s["points"][0]
    draws = s["spec"]["draws"]
    k = round(pt["p_stable_U0"] * draws)
    a, b = wilson_interval(k, draws)
    n["sweep_draws"] = str(draws)
    n["sweep_p_U0"] = f"{100 * pt['p_stable_U0']:.2f} %"
    n["sweep_p_U0_ci"] = f"{100 * a:.0f}-{100 * b:.0f} %"
    n["lpc_summary"] = _lpc_summary()
    sc = _schedules()
    n["lqr_decay_035"] = f"{sc['lqr_decay']:.4f} 1/s"
    n["req_decay_035"] = f"{sc['need']:.4f} 1/s"
    n["lqr_rate"] = (f"at least {sc['lqr_rate']:g} m/s^2" if sc["lqr_rate"] >= 100.0 else
                     f"{sc['lqr_rate']:.3g} m/s^2")
    n["sched_rate"] = f"{sc['sched_rate']:.3g} m/s^2"
    n["sched_knots"] = str(sc["knots"])
    n["robust_decay_035"] = f"{sc['robust_decay']:.4f} 1/s"
    n["robust_rate"] = (f"at least {sc['robust_rate']:g} m/s^2" if sc["robust_rate"] >= 100.0 else
                        f"{sc['robust_rate']:.3g} m/s^2")
    n["robust_Kq"] = f"{sc['robust_Kq']:.3g}"
    n["sched_Kq"] = f"{sc['sched_Kq']:.3g}"
    n["Kq_ratio"] = f"{sc['robust_Kq'] / sc['sched_Kq']:.0f}"
    sh = _sampled_share()
    n["sample_draws"] = f"{sh.draws:,}"
    n["sample_share"] = f"{100 * sh.share:.1f} +- {100 * sh.to_dict()['standard_error']:.1f} %"
    c0, c1 = sh.to_dict()["ci95"]
    n["sample_ci"] = f"{100 * c0:.1f}-{100 * c1:.1f} %"
    rho = sorted(((c, v["hi"]) for c, v in pt["sensitivity"].items() if v.get("hi") is not None),
                 key=lambda t: -abs(t[1]))
    n["sweep_rho1_name"], n["sweep_rho1"] = rho[0][0], f"{rho[0][1]:.2f}"
    n["sweep_rho2_names"] = f"{rho[1][0]} and {rho[2][0]}".replace("m_prime", "m'")
    u = np.array(s["u_ratio"])
    p = np.array(pt["p_stable"])
    below = (u > pt["nominal"]["lo"]) & (u < 1.0)
    j = int(np.argmin(np.where(below, p, np.inf)))
    n["sweep_min_u"], n["sweep_min_p"] = f"{u[j]:.2f}", f"{100 * p[j]:.1f} %"
    # the contiguous run of speeds around that minimum where fewer than 99 % are stable
    i0 = i1 = j
    while i0 > 0 and below[i0 - 1] and p[i0 - 1] < 0.99:
        i0 -= 1
    while i1 < len(u) - 1 and below[i1 + 1] and p[i1 + 1] < 0.99:
        i1 += 1
    n["sweep_band_lo"], n["sweep_band_hi"] = f"{u[i0]:.2f}", f"{u[i1]:.2f}"
    n["sweep_grid"] = str(len(u))

    ds, cmp = _controllers()
    by = {sm.controller_type: sm for sm in cmp.summaries}
    n["delta_sat_deg"] = f"{math.degrees(ds[1].delta_sat):.1f} deg"
    n["steady_pp"] = f"{by['pole_placement'].steady_depth_error:.0f} m"
    n["steady_lqr"] = f"{by['lqr'].steady_depth_error:.2f} m"
    n["integral_hi"] = _f(by["integral"].stable_interval[1], 4)
    cb = _integral_cycles()
    top = max(cb.branches, key=lambda br: -abs(br.hopf_u_ratio - by["integral"].stable_interval[1]))
    n["integral_omega"] = f"{top.hopf_omega:.4f}"
    far = min(top.points, key=lambda q: q.u_ratio)
    n["integral_reach_u"], n["integral_reach_deg"] = f"{far.u_ratio:.2f}", f"{far.amplitude['theta_deg']:.0f} deg"

    fb = _folds_tc10()
    h1 = min(fb.branches, key=lambda br: br.hopf_u_ratio)
    lpc = [q for kind, q in h1.special if kind == "LPC"][0]
    n["fold_u"], n["fold_deg"] = f"{lpc.u_ratio:.6f}", f"{lpc.amplitude['theta_deg']:.1f} deg"

    o = _optimize()
    m_lmi, m_pp = o["verified"][1] - 1.0, o["pole_placement"]["verified"][1] - 1.0
    n["opt_pp"], n["opt_lmi"] = f"{m_pp:.3f}", f"{m_lmi:.3f}"
    n["opt_ratio"] = f"{m_lmi / m_pp:.1f} times"
    n["opt_peak_pp"] = f"{o['pole_placement']['peak_deflection_deg']:.1f}"
    n["opt_peak_lmi"] = f"{o['peak_deflection_deg']:.1f} deg"

    n["opt_cert_hi"], n["opt_pdl_hi"] = f"{o['certified'][1]:.3f}", f"{o['pdl_certified'][1]:.3f}"
    n["opt_exact_hi"] = f"{o['verified'][1]:.3f}"

    import workbench as wb
    from workbench.bifurcation.maps import bifurcation_map

    gh = sorted((p for p in bifurcation_map(d, codim2=True).codim2 if p.kind == "GH"), key=lambda p: p.u_ratio)
    for k, p in enumerate(gh[:2], start=1):
        n[f"gh{k}"] = f"({p.u_ratio:.6f}, {p.T_C:.6f})"
        n[f"gh{k}_l2"] = f"{p.l2:+.2e}"
    for kind, f, fmt in (("BT", "codim2-bt-npsauv.toml", "(U/U0, T_C') = ({:.4f}, {:.3f})"),
                         ("ZH", "codim2-zh-suboff-slow.toml", "({:.4f}, {:.4f})"),
                         ("HH", "codim2-hh-suboff.toml", "({:.3f}, {:.3f})")):
        dd = wb.load_design(ROOT / "designs" / f)
        bm = bifurcation_map(dd, codim2=True)
        p = [q for q in bm.codim2 if q.kind == kind][0]
        n[f"{kind.lower()}_pt"] = fmt.format(p.u_ratio, p.T_C)
        c = p.unfolding.coefficients
        if kind == "BT":
            n["bt_b"] = f"{c['b']:.2e}"
            n["bt_c"] = f"{c['c']:.2e}"
            n.update(_bt_scan(dd, p))
        elif kind == "ZH":
            n["zh_nf"] = f"g011 = {c['g011']:.4f}, Re g110 = {c['g110']:.5f}"
        else:
            n["hh_nf"] = (f"{p.unfolding.case}: p11 = {c['p11']:.2e}, p12 = {c['p12']:.2e}, p21 = {c['p21']:.2e}, "
                          f"p22 = {c['p22']:.3f}; theta = {c['theta']:.2e}, delta = {c['delta']:.3f}")
            n.update(_hh_slow_torus(dd, p, bm))
    from workbench.bifurcation.atlas_scan import _hopf_points, _scan_branch

    nps, T_slow = wb.load_design(ROOT / "designs" / "npsauv-baseline.toml"), 15.1949
    hopf = _hopf_points(nps, T_slow)
    h = min(hopf, key=lambda c: abs(c[0] - 0.9989))  # the slow pair's Hopf point
    rec = _scan_branch(nps, T_slow, h, True, 60.0, others=tuple(c[0] for c in hopf))[2]
    n["slow_T"], n["slow_u0"], n["slow_u1"] = f"{rec['last_period']:.1e} s", f"{h[0]:.3f}", f"{rec['last_u_ratio']:.3f}"
    n["slow_moved"] = re.search(r"\(([-+.e\d]+) since", rec["end"]).group(1)
    def eq_points(f, kinds=("BT", "ZH", "HH")):  # the design's such points in its own (default) window
        return [q for q in bifurcation_map(wb.load_design(ROOT / "designs" / f), codim2=True).codim2 if q.kind in kinds]

    (zh,), (hh,) = eq_points("suboff-slow.toml", ("ZH",)), eq_points("suboff-bowplanes.toml", ("HH",))
    n["slow_zh_pt"], n["bow_hh_pt"] = f"({zh.u_ratio:.4f}, {zh.T_C:.3f})", f"({hh.u_ratio:.3f}, {hh.T_C:.3f})"
    n.update(_secondary(zh))
    others = [q for f in ("suboff-baseline.toml", "npsauv-baseline.toml", "suboff-high-zgb.toml") for q in eq_points(f)]
    n["codim2_none"] = "no BT, ZH or HH point" if not others else f"{len(others)} BT, ZH or HH points"
    cs10 = wb.find_crossings(wb.load_design(ROOT / "designs" / "suboff-baseline.toml", ["T_C=10"]))
    n["h1_tc10_u"] = f"{min(c.u_ratio for c in cs10.crossings if c.kind == 'hopf'):.3f}"

    rb = _robust()
    base, lqr = rb["suboff-baseline"], rb["suboff-lqr"]
    n["robust_n"] = str(len(base.box))
    c = base.counterexample
    n["robust_base"] = base.status.replace("_", " ").replace("U0", "U0")
    n["robust_base_eig"] = f"{c['max_real_eig']:.3f} 1/s"
    box = {k: (a, b) for k, a, b in base.box}
    vertex = all(v in box[k] for k, v in c["multipliers"].items())
    n["robust_base_where"] = ("a vertex of the box (every coefficient at one end of its band)" if vertex
                              else "a vehicle inside the box")
    n["robust_lqr_lo"], n["robust_lqr_hi"] = f"{lqr.proven_interval[0]:.4f}", f"{lqr.proven_interval[1]:.2f}"
    n["robust_lqr_worst"] = f"{lqr.worst_found[0]:.4f}"
    n["robust_lqr_nominal"] = f"{lqr.nominal_interval[0]:.4f}"
    n["robust_lqr_cells"] = str(lqr.cells)

    from workbench.linear.loop_margins import loop_margins

    lm = loop_margins(d)
    n["lm_disk_u0"] = f"{lm.at_U0('disk'):.3f}"
    n["lm_dgm_u0"] = f"{lm.at_U0('disk_gain_db'):.2f} dB"
    n["lm_dpm_u0"] = f"{lm.at_U0('disk_phase_deg'):.1f} deg"
    (dip, dip_u), = lm.dips("disk")
    n["lm_dip"] = f"{dip:.4f} at U/U0 = {dip_u:.3f}"
    lq = loop_margins(wb.load_design(ROOT / "designs" / "suboff-lqr.toml"))
    n["lm_lqr_dgm_u0"] = f"{lq.at_U0('disk_gain_db'):.1f} dB"
    w = lq.worst("disk_gain_db")
    n["lm_lqr_worst"] = f"{w[0]:.1f} dB at U/U0 = {w[1]:.3f}"

    from workbench.bifurcation.describing import rate_limit_cycles

    sv = wb.load_design(ROOT / "designs" / "suboff-servo.toml")
    cs_sv = wb.find_crossings(sv)
    lo_sv, hi_sv = cs_sv.stable_interval()
    n["servo_iv"] = f"{lo_sv:.4f} < U/U0 < {hi_sv:.4f}"
    window = [r for r in cs_sv.stable_ranges if r[1] < lo_sv]
    n["servo_window"] = f"{window[-1][1]:.4f} to {lo_sv:.4f}"
    df, = rate_limit_cycles(sv, 1.0)
    from workbench.model.vectorfield import RATE_WIDTH

    n["rate_bound"] = f"{RATE_WIDTH * math.log(2) / 2:.4f} R"
    n["servo_df"] = f"period {df.period:.1f} s, plane command {math.degrees(df.command_amplitude):.2f} deg"

    ob = wb.load_design(ROOT / "designs" / "suboff-observer.toml")
    lo_ob, hi_ob = wb.find_crossings(ob).stable_interval()
    n["obs_iv"] = f"{lo_ob:.4f} < U/U0 < {hi_ob:.4f}"
    n["obs_dm_u0"] = f"{loop_margins(ob).at_U0('disk'):.3f}"
    n["servo_dm_u0"] = f"{loop_margins(sv).at_U0('disk'):.3f}"

    n.update(_slow_onto())

    dl = _drag_laws()
    r = dl["ratio_drag"]
    n["drag_match"] = f"{100 * min(abs(x - 1) for x in r):.0f}-{100 * max(abs(x - 1) for x in r):.0f} %"
    n["drag_paper"] = f"{np.median(dl['paper_over_sim']):.0f}-fold"
    n["nodrag_match"] = f"{100 * abs(dl['ratio_nodrag'] - 1):.0f} %"
    return n


# -- docs/vehicles.md, written whole from the presets ------------------------------------

def vehicles_md() -> str:
    """The text of docs/vehicles.md: every preset value with its unit and source."""
    import tomllib
    from importlib import resources

    lines = ["# Vehicles: every value and its source", "",
             "Written by `docs/docnumbers.py` from the preset files in `workbench/model/vehicles/presets/`; a test "
             "checks that it is current.  A value marked **assumed** is in no source: it is the project's "
             "documented choice, and a design can override it.  Coefficients are in the prime system on the "
             "vehicle's length L (forces by 1/2 rho U^2 L^2, moments by 1/2 rho U^2 L^3, with the matching "
             "powers of U and L for rates and accelerations).  The sign of every moment follows M = -x Z "
             "(docs/conventions.md).", ""]
    for name in ("suboff", "npsauv"):
        data = tomllib.loads((resources.files("workbench.model.vehicles") / "presets" / f"{name}.toml").read_text())
        v = data["vehicle"]
        lines += [f"## `{name}`: {v.get('title', name)}", ""]
        if v.get("notes"):
            lines += [v["notes"], ""]
        refs = data.get("references", {})
        if refs:
            lines += ["Sources:", ""] + [f"- `{k}`: {t}" for k, t in refs.items()] + [""]
        lines += ["| table | key | value | unit | source | note |", "|---|---|---|---|---|---|"]
        for table, entries in data.items():
            if table in ("vehicle", "references") or not isinstance(entries, dict):
                continue
            for key, e in entries.items():
                if not isinstance(e, dict):
                    lines.append(f"| {table} | {key} | {e} | | | |")
                    continue
                val = e.get("value", e.get("band"))
                if "band" in e:
                    val = f"+-{100 * e['band']:g} %"
                src = "**assumed**" if e.get("assumed") else f"`{e.get('source', '')}`" if e.get("source") else ""
                note = str(e.get("note", "")).replace("|", "/")
                lines.append(f"| {table} | {key} | {val} | {e.get('unit', '')} | {src} | {note} |")
        lines.append("")
    lines += [
        "## What the seed paper says a model with these data should show", "",
        "The paper gives neither its exact z_GB, alpha, bow-plane data, C_D nor delta_sat for each figure, so "
        "these are compared in shape and magnitude (the tests cite this section):", "",
        "- The pitchfork (stern-plane reversal) is a vertical line on the T_C' against U/U0 map; at U0 = 2.7 m/s "
        "the paper puts it near 1.2 kt at the baseline z_GB and 2.4 kt at z_GB = 12 cm.  With the SUBOFF data "
        "above it comes out near 1.1 kt (3 cm) and 2.2 kt (12 cm): the reversal speed scales with sqrt(z_GB) "
        "and goes to zero as alpha -> 1.",
        "- Near U0 at T_C' = 4.75, a Hopf crossing at about 1.02 U0 with omega0 about 0.056 rad/s (Table 2, "
        "point d).",
        "- The eigenvalue tables list a near-zero real eigenvalue (of order -1e-4 1/s) beside the oscillatory "
        "pair (Table 1, points a-c): a crossing detector that labels a crossing by the eigenvalue nearest the "
        "axis is misled by it.",
        "- The linear maps are identical over a 10:1 range of control-plane effectiveness (Section 5.2); the "
        "Hopf criticality is not.",
        "- Roddy prints the stability index G_v = -1.162874, which follows from G_v = 1 - M'w (Z'q + m') / "
        "[Z'w (M'q - x'_G m')] with the coefficients above (a check the tests keep).", ""]
    return "\n".join(lines)


# -- checking and writing ---------------------------------------------------------------

def stale(values: dict[str, str] | None = None) -> list[str]:
    """Every marker whose text differs from today's value, unknown markers, and a stale
    docs/vehicles.md, as lines "file: NAME: 'old' -> 'new'"."""
    values = numbers() if values is None else values
    out = []
    for rel in DOCS:
        path = ROOT / rel
        if not path.exists():
            continue
        for m in MARKER.finditer(path.read_text(encoding="utf-8")):
            name, old = m.group(1), m.group(2)
            if name not in values:
                out.append(f"{rel}: {name}: unknown number")
            elif old != values[name]:
                out.append(f"{rel}: {name}: {old!r} -> {values[name]!r}")
    vm = ROOT / "docs" / "vehicles.md"
    if not vm.exists() or vm.read_text(encoding="utf-8") != vehicles_md():
        out.append("docs/vehicles.md: not current")
    return out


def write(values: dict[str, str] | None = None) -> None:
    """Rewrite every marker and docs/vehicles.md with today's values."""
    values = numbers() if values is None else values
    for rel in DOCS:
        path = ROOT / rel
        if not path.exists():
            continue
        text = path.read_text(encoding="utf-8")
        new = MARKER.sub(lambda m: f"<!--n:{m.group(1)}-->{values.get(m.group(1), m.group(2))}<!--/n-->", text)
        if new != text:
            path.write_text(new, encoding="utf-8")
    (ROOT / "docs" / "vehicles.md").write_text(vehicles_md(), encoding="utf-8")


if __name__ == "__main__":
    if "--check" in sys.argv[1:]:
        bad = stale()
        print("\n".join(bad) or "every number in the docs is current")
        sys.exit(1 if bad else 0)
    vals = numbers()
    write(vals)
    for k, v in sorted(vals.items()):
        print(f"{k} = {v}")
