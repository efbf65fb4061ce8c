"""PDF design reports: every figure and table a design review needs, reproducibly.

``build_report(designs, path)`` writes a multi-page vector PDF (matplotlib, no LaTeX):

1. Design summary: vehicle, the source of its data and every assumption, the design
   parameters, gains, nominal poles, and the verdict in one sentence.
2. Bifurcation map (several designs: their boundaries overlaid, with a legend).
3. First Lyapunov coefficient along each Hopf boundary (the paper's Fig. 4).
4. Root locus in U with the break-in points (Fig. 6).
5. Eigenvalues at the chosen and at the critical points (Tables 1 and 2).
6. Time histories at a stable, a cycling and a departing point.
7. Amplitude response (Fig. 5).
8. The parameter studies the design asks for (``[report] studies = [...]``).
9. How every number was computed: methods, tolerances, versions.

The file is byte-identical for the same inputs and versions (no timestamps in the
PDF metadata, deterministic ids) and written atomically: to a temporary file in the
same folder, renamed into place only when complete, so an interrupted run leaves any
previous report untouched.
"""

from __future__ import annotations

import platform
import sys
import textwrap
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure  # pages are Figures, not pyplot: no backend is changed

from . import __version__, plots
from .analysis.crossings import find_crossings
from .analysis.eigen import eigen_sweep
from .analysis.maps import bifurcation_map
from .analysis.normal_form import with_normal_forms
from .analysis.simulate import simulate
from .analysis.verification import amplitude_response, eigen_tables
from ._format import complex_text
from .control_law import design_gains, nominal_poles
from .design import Design

__all__ = ["build_report", "PAGE_TITLES", "verdict", "cycling_point"]

PAGE = (11.69, 8.27)  # A4 landscape, inches
PAGE_TITLES = ("Design summary", "Bifurcation map", "First Lyapunov coefficient along the boundaries",
               "Root locus in U", "Eigenvalues at the chosen and critical points", "Time histories",
               "Amplitude response", "Parameter study", "How the numbers were computed")


class Progress:
    """A one-line progress bar on standard error, only on a terminal."""

    def __init__(self, total: int, enabled: bool):
        self.total, self.n = total, 0
        self.enabled = enabled and sys.stderr.isatty()

    def step(self, label: str) -> None:
        self.n += 1
        if self.enabled:
            done = int(30 * self.n / self.total)
            sys.stderr.write(f"\r[{'#' * done}{'.' * (30 - done)}] {self.n}/{self.total} {label:<40}")
            sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")


def _page(title: str, number: int) -> Figure:
    fig = Figure(figsize=PAGE)
    fig.text(0.04, 0.955, f"{number}. {title}", fontsize=16, fontweight="bold", va="top")
    return fig


def file_label(source: str) -> str:
    """A file named by its name and content hash, not by the path it was given by, so
    that the same design read by a relative or an absolute path gives the same bytes."""
    import hashlib

    p = Path(source)
    if source == "built-in" or source.startswith("preset:") or not p.is_file():
        return source
    return f"{p.name} (sha256 {hashlib.sha256(p.read_bytes()).hexdigest()[:12]})"


def _fmt(v, spec=".4g"):
    return "-" if v is None else format(v, spec)


def verdict(design: Design, cs) -> str:
    """The one-sentence verdict: stable interval and what closes it."""
    iv = cs.stable_interval()
    if iv is None:
        return f"At T_C' = {design.T_C:g} the closed loop has no verified stable speed range: {cs.stability.reason}."
    lo, hi = iv
    by = {c.u_ratio: c for c in cs.crossings}

    def side(u, default):
        if u is None:
            return default
        c = by[u]
        name = "stern-plane reversal (pitchfork)" if c.kind == "pitchfork" else "Hopf bifurcation"
        return f"a {c.criticality or ''} {name} at U/U0 = {u:.4f}".replace("  ", " ")

    lo_s = "the map's lower edge" if lo is None else f"{lo:.4f}"
    hi_s = "the map's upper edge" if hi is None else f"{hi:.4f}"
    speeds = ""
    if lo is not None and hi is not None:
        speeds = f" ({lo * design.U0:.2f} to {hi * design.U0:.2f} m/s)"
    return (f"At T_C' = {design.T_C:g} the closed loop is stable for {lo_s} < U/U0 < {hi_s}{speeds}; "
            f"the range is closed below by {side(lo, 'nothing within the map')} and above by "
            f"{side(hi, 'nothing within the map')}.")


def _summary_page(design: Design, cs, number: int, extra: list[Design]) -> Figure:
    fig = _page(PAGE_TITLES[0], number)
    v = design.vehicle
    K = design_gains(design)
    poles = nominal_poles(design)
    wrap = lambda s, w=95: "\n".join(textwrap.wrap(s, w))  # noqa: E731
    fig.text(0.04, 0.90, wrap(verdict(design, cs), 120), fontsize=11.5, va="top", color="#1f3f7f")
    left = [
        f"Design: {design.name}  ({file_label(design.source)})",
        f"Vehicle: {v.title}",
        f"  data: {file_label(v.path)}; L = {v.L:g} m, m = {v.m:.1f} kg, I_y = {v.I_y:.1f} kg m^2",
        f"  stability index G_v = {v.stability_index:.6f}",
        "",
        f"U0 = {design.U0:g} m/s    z_GB = {design.z_GB:g} m    alpha = {design.alpha:g}",
        f"T_C' = {design.T_C:g}  (T_C = {design.T_C_seconds:.3f} s)    x_GB = {design.x_GB:g} m",
        f"delta_sat = {design.delta_sat:g} rad    C_D = {design.C_D:g}    plane_scale = {design.plane_scale:g}",
        "",
        "Gains (delta = -K x; theta, w, q, z in SI):" + (" explicit, from the design file" if design.K else
                                                        " pole placement, all poles at -1/T_C"),
        "  K = [" + ", ".join(f"{k:.6g}" for k in K) + "]",
        "Nominal closed-loop poles at U0 (1/s):",
        "  " + ", ".join(complex_text(p) for p in poles),
        "",
        "Crossings of the imaginary axis at the design T_C':",
    ]
    for c in cs.crossings:
        left.append(f"  U/U0 = {c.u_ratio:.5f}  {c.kind:<9} omega = {c.omega:.4f} rad/s  "
                    f"l1 = {_fmt(c.l1, '.3g')}  d2 = {_fmt(c.d2, '.3g')}")
        left.append(f"{'':>20}{c.criticality or ''}")
    fig.text(0.04, 0.80, "\n".join(left), fontsize=8.4, va="top", family="monospace")
    src = ["Sources of the vehicle data:"]
    for key, ref in v.references.items():
        src.append(wrap(f"[{key}] {ref}", 66))
    src.append("")
    src.append("Assumptions (values no source gives):")
    assumed = v.assumptions()
    if not assumed:
        src.append("  none")
    for key, p in assumed.items():
        src.append(wrap(f"- {key}: {p.note or 'assumed'}", 66))
    if design.C_D != v.C_D or design.delta_sat != v.delta_sat:
        src.append(wrap(f"- the design overrides C_D = {design.C_D:g}, delta_sat = {design.delta_sat:g} rad", 70))
    if extra:
        src.append("")
        src.append("Also in this report (their boundaries on the map page):")
        for d in extra:
            src.append(f"  {d.name} ({file_label(d.source)})")
    fig.text(0.63, 0.80, "\n".join(src), fontsize=8.2, va="top")
    return fig


def _map_page(bmaps, designs, number: int) -> Figure:
    fig = _page(PAGE_TITLES[1], number)
    single = len(designs) == 1
    ax = fig.add_axes([0.07, 0.09, 0.58, 0.80] if single else [0.07, 0.09 + 0.02 * len(designs) + 0.05,
                                                                0.58, 0.80 - 0.02 * len(designs) - 0.05])
    if single:
        plots.plot_map(bmaps[0], ax=ax)
    else:
        from .synthesis.compare import Comparison, summarize

        cmp = Comparison(designs=tuple(designs), maps=tuple(bmaps),
                         summaries=tuple(summarize(d, m) for d, m in zip(designs, bmaps)))
        plots.plot_comparison(cmp, ax=ax)
        lines = []
        for s in cmp.summaries:
            lo, hi = s.stable_interval or (None, None)
            where = ("no stable interval" if s.stable_interval is None else
                     f"stable U/U0 [{_fmt(lo, '.4f')}, {_fmt(hi, '.4f')}]")
            lines.append(f"{s.name}: {where}, "
                         f"region I {100 * s.region_I_fraction:.1f} %, peak plane {s.peak_deflection_deg:.2f} deg")
        fig.text(0.07, 0.02, "\n".join(lines), fontsize=8, va="bottom")
    return fig


def _table_page(tables, number: int) -> Figure:
    fig = _page(PAGE_TITLES[4], number)
    text = tables.text().splitlines()
    fig.text(0.04, 0.88, "\n".join(text[1:]), fontsize=9.5, va="top", family="monospace")
    fig.text(0.04, 0.10, "Eigenvalues in 1/s (one of each conjugate pair shown).  Predicted T = 2 pi / "
             "Im(lambda) of the critical pair (at the point) or 2 pi / omega0 (at the crossing); measured T "
             "from the simulated pitch maxima.", fontsize=8.5, va="top", wrap=True)
    return fig


def cycling_point(design: Design, bmap) -> tuple[float, float] | None:
    """(U/U0, T_C') just past the supercritical Hopf point nearest the design point
    beyond which exactly one oscillatory pair is unstable: where a small limit cycle
    is expected."""
    from .analysis.eigen import classify_unstable, closed_loop_eigenvalues
    from .control_law import family_gains

    best = None
    for b in bmap.boundaries:
        if b.kind != "hopf" or b.l1 is None:
            continue
        for T, u, tr, l1 in zip(b.T_C, b.u_ratio, b.transversality, b.l1):
            if l1 >= 0:
                continue
            dist = abs(u - 1.0) + abs(T - design.T_C) / max(design.T_C, 1.0)
            if best is None or dist < best[0]:
                up = u + 0.01 * np.sign(tr)
                K = family_gains(design, [T])[0]
                nr, npair = classify_unstable(closed_loop_eigenvalues(design, up, K=K))
                if nr == 0 and npair == 1:
                    best = (dist, float(up), float(T))
    return None if best is None else best[1:]


def _time_history_page(design: Design, cs, bmap, number: int, duration: float) -> Figure:
    from .control_law import family_gains

    fig = _page(PAGE_TITLES[5], number)
    lo, hi = cs.stable_interval() or (None, None)
    points = [("stable: the design point" if cs.stability.ok else "the design point", 1.0, design.T_C)]
    cyc = cycling_point(design, bmap)
    if cyc is not None:
        points.append(("past the nearest supercritical Hopf point", cyc[0], cyc[1]))
    if hi is not None:
        points.append((f"beyond the upper boundary {hi:.3f}", min(hi + 0.05, design.u_ratio_range[1]),
                       design.T_C))
    gs = fig.add_gridspec(4, len(points), left=0.07, right=0.98, top=0.85, bottom=0.08, hspace=0.35, wspace=0.3)
    for j, (label, u, T) in enumerate(points):
        r = simulate(design, u, K=family_gains(design, [T])[0], duration=duration)
        axes = [fig.add_subplot(gs[i, j]) for i in range(4)]
        plots.plot_time_history(r, axes=axes)
        extra = f", period {r.period:.1f} s" if r.period else ""
        axes[0].set_title(f"{label}\nU/U0 = {u:.3f}, T_C' = {T:.3g}: {r.outcome.replace('_', ' ')}{extra}",
                          fontsize=8.5)
        for ax in axes:
            ax.tick_params(labelsize=7)
            ax.yaxis.label.set_size(8)
    return fig


def _methods_page(designs, number: int, quick: bool) -> Figure:
    from importlib.metadata import PackageNotFoundError, version

    def v(name):
        try:
            return version(name)
        except PackageNotFoundError:
            return "not installed"

    fig = _page(PAGE_TITLES[8], number)
    items = [
        "Model: vertical-plane heave and pitch (eqns 1-4), neutrally buoyant, speed U held constant; reduced "
        "coefficients from the constant mass matrix (eqns 6-8); cross-flow drag -1/2 rho C_D int b v|v| dx over "
        "the hull quadrature (moment signed by M = -x Z); plane saturation delta_sat tanh(delta/delta_sat).",
        "Gains: Ackermann's formula placing all four poles at -1/T_C at U0 (checked against python-control's "
        "acker and the paper's eqns 16-19), or the design's explicit gains.",
        "Crossings: the closed-loop characteristic polynomial is computed exactly as a polynomial in s and U/U0; "
        "pitchforks are the real roots of c0(u), Hopf points those of the Hurwitz determinant c1 c2 c3 - c1^2 - "
        "c0 c3^2 with c1/c3 > 0.  All roots are found (companion matrix), every sign change is bracketed and "
        "bisected to about 1e-11 relative; transversality from the implicit function theorem.",
        "Maps: the same for every T_C' level (400 by default), points joined into curves by prediction in "
        "(u, log omega), folds and near-horizontal stretches bridged with refined levels; regions from the "
        "eigenvalues on a grid.",
        "Normal forms: l1 by Kuznetsov's invariant formula (||q|| = 1, <p, q> = 1) on the third-order model, "
        "whose derivatives come from Taylor jets of the full model; the paper's K by its own route with "
        "T = [Im q, Re q, stable basis] (K + Q = omega0 l1 / 4); d2, the drag term, by 720-point cycle average.",
        "Simulation: scipy solve_ivp, DOP853, rtol 1e-9, max_step a twentieth of the shortest closed-loop period; "
        "events at |theta| = 90 deg and |z| = 100 m; outcome from the envelope trend over the last 40 % of the run.",
        "Periodic orbits: shooting (Newton, finite-difference Jacobian) with the period unknown and q(0) = 0; "
        "Floquet multipliers from the variational equations.",
        f"Settings: {'quick (fewer simulations and orbits)' if quick else 'full'} report.",
        f"Versions: workbench {__version__}, Python {platform.python_version()}, numpy {v('numpy')}, scipy "
        f"{v('scipy')}, matplotlib {v('matplotlib')}, python-control {v('control')}, cvxpy {v('cvxpy')}.",
        "Inputs: " + "; ".join(f"{d.name} from {file_label(d.source)}" for d in designs) + ".",
        "Reproduce: workbench report " + " ".join(Path(d.source).name for d in designs if d.source != "built-in")
        + " with the resolved parameters listed on page 1 (pass any that differ from the file with "
        "--set); the same inputs and versions give the same bytes.",
    ]
    y = 0.88
    for it in items:
        txt = "\n".join(textwrap.wrap("- " + it, 150))
        fig.text(0.04, y, txt, fontsize=8.8, va="top")
        y -= 0.028 * (txt.count("\n") + 1) + 0.02
    return fig


def build_report(designs, path, *, quick: bool = False, progress: bool = True):
    """Write the PDF report of ``designs`` (the first is reported in detail) to ``path``.

    Returns (path, verdict sentence)."""
    designs = list(designs)
    d = designs[0]
    studies = list(getattr(d, "report_studies", ()) or ())
    total = 8 + len(studies)
    prog = Progress(total, progress)
    path = Path(path)
    figs = []
    try:
        cs, nfs = with_normal_forms(find_crossings(d))
        prog.step("design summary")
        figs.append(_summary_page(d, cs, 1, designs[1:]))
        bmaps = [bifurcation_map(x, T_C_range=d.T_C_range, u_ratio_range=d.u_ratio_range,
                                 regions=(160, 260), codim2=True) for x in designs]
        prog.step("bifurcation maps")
        figs.append(_map_page(bmaps, designs, 2))
        fig = _page(PAGE_TITLES[2], 3)
        plots.plot_l1(bmaps[0], ax=fig.add_axes([0.08, 0.09, 0.86, 0.79]))
        figs.append(fig)
        prog.step("root locus")
        fig = _page(PAGE_TITLES[3], 4)
        plots.plot_root_locus(eigen_sweep(d, np.linspace(*d.u_ratio_range, 600)),
                              ax=fig.add_axes([0.08, 0.09, 0.80, 0.79]))
        figs.append(fig)
        prog.step("eigenvalue tables")
        figs.append(_table_page(eigen_tables(d, duration=600.0 if quick else 1000.0), 5))
        prog.step("time histories")
        figs.append(_time_history_page(d, cs, bmaps[0], 6, 800.0 if quick else 2000.0))
        prog.step("amplitude response")
        fig = _page(PAGE_TITLES[6], 7)
        amp = amplitude_response(d, n_sim=3 if quick else 6, orbit_steps=2 if quick else 4,
                                 duration=1500.0 if quick else 3000.0)
        plots.plot_amplitude_response(amp, ax=fig.add_axes([0.08, 0.09, 0.62, 0.79]))
        figs.append(fig)
        number = 8
        from .synthesis.studies import run_study

        for name in studies:
            prog.step(f"study {name}")
            st = run_study(d, name, levels=120 if quick else None)
            fig = _page(f"{PAGE_TITLES[7]}: {st.title}", number)
            if name == "trim":
                st.plot(ax=fig.add_axes([0.07, 0.25, 0.62, 0.62]))
            elif name == "planes":
                for k, (v, m) in enumerate(zip(st.family.values, st.family.maps)):
                    ax = fig.add_axes([0.06 + k * 0.47, 0.25, 0.42, 0.62])
                    plots.plot_map(m, ax=ax, legend=False, title=f"{st.family.parameter} = {v:g}")
            else:
                plots.plot_family(st.family, ax=fig.add_axes([0.07, 0.25, 0.62, 0.62]), title=st.title)
            fig.text(0.04, 0.19, st.text(), fontsize=8.2, va="top", family="monospace")
            figs.append(fig)
            number += 1
        prog.step("methods")
        figs.append(_methods_page(designs, number, quick))
        _write_pdf(figs, path)
    finally:
        prog.close()
    return path, verdict(d, cs)


def _write_pdf(figs, path: Path) -> None:
    from ._atomic import atomic_write

    meta = {"Title": "Dive-plane stability report", "Creator": f"workbench {__version__}",
            "Producer": f"workbench {__version__} (matplotlib)", "CreationDate": None, "ModDate": None}

    def write(tmp):
        with PdfPages(tmp, metadata=meta) as pdf:
            for fig in figs:
                pdf.savefig(plots.quantize_figure(fig))

    atomic_write(path, write)
