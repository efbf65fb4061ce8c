"""Interactive tuning of alpha, z_GB, T_C' and U0 on the live bifurcation map.

A matplotlib figure in the manner of python-control's ``sisotool``: sliders for the
bow-to-stern plane ratio alpha, the metacentric height z_GB, the time constant T_C'
and the nominal speed U0; the map redraws on every move, with the design point and
its stable speed interval; a click on the map simulates the nonlinear closed loop at
that (U/U0, T_C') and shows the response; buttons save the current design as a design
file and write a report.  Works in any interactive backend, in Jupyter with ipympl
(``%matplotlib widget``), and headless under Agg (the sliders' ``set_val`` and
synthetic events drive it in tests).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.widgets import Button, Slider

from .analysis.crossings import find_crossings
from .analysis.maps import bifurcation_map, region_grid
from .analysis.simulate import simulate
from .control_law import family_gains
from .design import Design
from .errors import InputError

__all__ = ["Tuner"]


class Tuner:
    """The tuner window.

    Parameters
    ----------
    design : Design
        Starting design.
    fig : matplotlib Figure, optional
        Figure to draw in (default: a new pyplot figure).
    levels : int
        T_C' levels of the live map (fewer than a report's, for speed: a slider move
        recomputes the map, l1 and regions and redraws in under 100 ms).
    save_path, report_path : path, optional
        Where the buttons write (default designs/NAME-tuned.toml, reports/NAME-tuned.pdf).
    """

    SLIDERS = (("alpha", "alpha", 0.0, 1.0), ("z_GB", "z_GB (m)", 0.005, 0.25),
               ("T_C", "T_C'", 0.5, 30.0), ("U0", "U0 (m/s)", 0.3, 6.0))

    def __init__(self, design: Design, fig=None, *, levels: int = 80, save_path=None,
                 report_path=None, duration: float = 1000.0):
        import matplotlib.pyplot as plt

        self.base = design
        self.design = design
        self.levels = levels
        self.duration = duration
        self.save_path = Path(save_path or Path("designs") / f"{design.name}-tuned.toml")
        self.report_path = Path(report_path or Path("reports") / f"{design.name}-tuned.pdf")
        self.fig = fig or plt.figure(figsize=(12.5, 7.2))
        f = self.fig
        # matplotlib holds widget callbacks weakly: the figure keeps its tuner alive, so
        # ``Tuner(design)`` works without the caller keeping a reference.
        f._workbench_tuner = self
        self.ax_map = f.add_axes([0.06, 0.30, 0.50, 0.62])
        self.ax_resp = f.add_axes([0.65, 0.52, 0.32, 0.38])
        self.ax_info = f.add_axes([0.65, 0.30, 0.32, 0.16])
        self.ax_info.axis("off")
        self.sliders: dict[str, Slider] = {}
        for k, (key, label, lo, hi) in enumerate(self.SLIDERS):
            ax = f.add_axes([0.12, 0.20 - 0.045 * k, 0.44, 0.03])
            init = getattr(design, key)
            if key == "alpha" and not design.vehicle.has_bow_planes:
                hi = 1e-9  # no bow planes: alpha stays 0
            s = Slider(ax, label, lo, hi, valinit=min(max(init, lo), hi))
            s.on_changed(self._changed)
            self.sliders[key] = s
        self.b_save = Button(f.add_axes([0.65, 0.08, 0.14, 0.05]), "Save design")
        self.b_report = Button(f.add_axes([0.82, 0.08, 0.15, 0.05]), "Write report")
        self.b_save.on_clicked(lambda _e: self.save())
        self.b_report.on_clicked(lambda _e: self.write_report())
        self.cid = f.canvas.mpl_connect("button_press_event", self._clicked)
        self.message = ""
        self.bmap = None
        self.interval = (None, None)
        self.interval_reason = None
        self.last_click = None
        self.last_simulation = None
        self.update()

    # -- state --------------------------------------------------------------------
    def _changed(self, _val) -> None:
        self.update()

    def set(self, **values) -> None:
        """Move sliders programmatically, e.g. ``tuner.set(alpha=0.5, z_GB=0.06)``."""
        for k, v in values.items():
            self.sliders[k].set_val(v)

    def current(self) -> Design:
        vals = {k: float(s.val) for k, s in self.sliders.items()}
        if not self.base.vehicle.has_bow_planes:
            vals["alpha"] = 0.0
        return self.base.with_(**vals)

    def _setup_map(self) -> None:
        """Create the map's artists once; ``update`` only changes their data."""
        from matplotlib.collections import LineCollection
        from matplotlib.colors import BoundaryNorm, ListedColormap

        from . import plots

        d, ax = self.design, self.ax_map
        self.grid_u = np.linspace(*d.u_ratio_range, 120)
        self.grid_T = np.linspace(*d.T_C_range, 60)
        cmap = ListedColormap([plots.REGION_COLOURS[r] for r in plots.REGION_ORDER])
        self.mesh = ax.pcolormesh(self.grid_u, self.grid_T, np.zeros((60, 120)), cmap=cmap,
                                  norm=BoundaryNorm(np.arange(-0.5, 5.5), 5), shading="nearest")
        self.lc = {crit: LineCollection([], colors=plots.CRITICALITY_COLOURS[crit], linewidths=1.8,
                                        label=plots.CRITICALITY_TEXT[crit])
                   for crit in ("supercritical", "subcritical")}
        for lc in self.lc.values():
            ax.add_collection(lc)
        (self.pitchfork_line,) = ax.plot([], [], color="black", ls="--", lw=1.6, label="P pitchfork")
        (self.interval_line,) = ax.plot([], [], color="gold", lw=3, alpha=0.9, gid="stable-interval",
                                        label="stable interval at T_C'")
        (self.point,) = ax.plot([], [], marker="*", ms=13, color="gold", mec="black", ls="none",
                                label="design point")
        (self.click_marker,) = ax.plot([], [], "o", mfc="none", mec="black", ms=9, ls="none")
        self.labels: list = []
        ax.set_xlim(*d.u_ratio_range)
        ax.set_ylim(*d.T_C_range)
        ax.set_xlabel("speed ratio U / U0")
        ax.set_ylabel("control time constant T_C'")
        handles = [self.lc["supercritical"], self.lc["subcritical"], self.pitchfork_line,
                   self.interval_line, self.point]
        self.ax_info.legend(handles=handles, loc="lower left", fontsize=7.5, frameon=False, ncol=2,
                            bbox_to_anchor=(0.0, -0.35))

    def update(self) -> None:
        """Recompute the map for the slider values and redraw (artists updated in place)."""
        from . import plots

        try:
            d = self.current()
            bmap = bifurcation_map(d, levels=self.levels)
            cs = find_crossings(d)
        except InputError as exc:  # e.g. U0 at the reversal speed: say so, keep the old map
            self.message = str(exc)
            self._info()
            self.fig.canvas.draw_idle()
            return
        first = self.bmap is None
        self.design, self.bmap = d, bmap
        if first:
            self._setup_map()
        self.interval = cs.stable_interval()
        self.interval_reason = cs.stability.reason
        self.message = ""
        grid = region_grid(d, self.grid_u, self.grid_T)
        self.mesh.set_array(plots._region_index(grid).ravel())
        segs = {"supercritical": [], "subcritical": []}
        pf_u, pf_T = [], []
        for t in self.labels:
            t.remove()
        self.labels = []
        for b in bmap.boundaries:
            if b.kind == "pitchfork":
                pf_u, pf_T = list(b.u_ratio), list(b.T_C)
            else:
                pts = np.column_stack([b.u_ratio, b.T_C])
                crit = np.where(b.l1[1:] < 0, "supercritical", "subcritical")
                for k in range(len(pts) - 1):
                    segs[crit[k]].append(pts[k:k + 2])
            i = int(np.argmax(b.T_C))
            self.labels.append(self.ax_map.annotate(b.label, (b.u_ratio[i], b.T_C[i]), xytext=(3, -11),
                                                    textcoords="offset points", fontsize=9,
                                                    fontweight="bold", clip_on=True))
        for crit, lc in self.lc.items():
            lc.set_segments(segs[crit])
        self.pitchfork_line.set_data(pf_u, pf_T)
        if self.interval is None:
            self.interval_line.set_data([], [])
        else:
            lo, hi = self.interval
            lo = d.u_ratio_range[0] if lo is None else lo
            hi = d.u_ratio_range[1] if hi is None else hi
            self.interval_line.set_data([lo, hi], [d.T_C, d.T_C])
        self.point.set_data([1.0], [d.T_C])
        self.ax_map.set_title(f"{d.vehicle.name}: U0 = {d.U0:.3g} m/s, z_GB = {100 * d.z_GB:.3g} cm, "
                              f"alpha = {d.alpha:.2f}", fontsize=10)
        self._info()
        self.fig.canvas.draw_idle()

    def _info(self) -> None:
        d = self.design
        f = lambda v: "edge" if v is None else f"{v:.4f}"  # noqa: E731
        where = (f"no stable interval ({self.interval_reason})" if self.interval is None else
                 f"stable for U/U0 in [{f(self.interval[0])}, {f(self.interval[1])}]")
        lines = [f"{d.name}",
                 f"T_C' = {d.T_C:.3g}: {where}",
                 "click the map to simulate a point"]
        if self.message:
            lines.append(self.message)
        if not hasattr(self, "info_text"):
            self.info_text = self.ax_info.text(0.0, 1.0, "", va="top", fontsize=9, wrap=True)
        self.info_text.set_text("\n".join(lines))
        self.info_text.set_color("#a00000" if self.message else "black")

    # -- events -------------------------------------------------------------------
    def _clicked(self, event) -> None:
        if event.inaxes is not self.ax_map or event.xdata is None:
            return
        self.simulate_at(float(event.xdata), float(event.ydata))

    def simulate_at(self, u_ratio: float, T_C: float):
        """Simulate the closed loop at (U/U0, T_C') and show the pitch response."""
        d = self.design
        K = family_gains(d, [T_C])[0]
        r = simulate(d, u_ratio, K=K, duration=self.duration, max_extend=1.0)
        self.last_click, self.last_simulation = (u_ratio, T_C), r
        ax = self.ax_resp
        ax.clear()
        ax.plot(r.t, np.degrees(r.x[0]), lw=0.9, color="#1f5fb4", gid="response")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("theta (deg)")
        extra = f", period {r.period:.1f} s" if r.period else ""
        ax.set_title(f"U/U0 = {u_ratio:.3f}, T_C' = {T_C:.3g}: {r.outcome.replace('_', ' ')}{extra}",
                     fontsize=9)
        ax.grid(True, lw=0.3)
        self.click_marker.set_data([u_ratio], [T_C])
        self.fig.canvas.draw_idle()
        return r

    def save(self, path=None) -> Path:
        """Write the current design as a design file (loads back to the shown state)."""
        from dataclasses import replace

        from ._atomic import atomic_write

        path = Path(path or self.save_path)
        path.parent.mkdir(parents=True, exist_ok=True)
        d = replace(self.design, name=f"{self.base.name}-tuned")
        text = d.to_toml(f"Tuned with `workbench tune` from {self.base.source}.")
        atomic_write(path, lambda tmp: Path(tmp).write_text(text))
        self.message = f"design written to {path}"
        self._info()
        self.fig.canvas.draw_idle()
        return path

    def write_report(self, path=None) -> Path:
        """Write a (quick) report of the current design."""
        from .report import build_report

        path = Path(path or self.report_path)
        path.parent.mkdir(parents=True, exist_ok=True)
        build_report([self.design], path, quick=True, progress=False)
        self.message = f"report written to {path}"
        self._info()
        self.fig.canvas.draw_idle()
        return path
