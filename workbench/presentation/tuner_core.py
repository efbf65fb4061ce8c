"""What every tuner front end shares: the sliders, the state and its history, the map's
drawable pieces, the text panel and the design a Save writes (issue 26).

The Tk/Qt/ipympl window (:mod:`.tune`) and the browser app (:mod:`.web`) differ only in
their widgets.  Both take from here:

- :data:`SLIDERS`, the tuned parameters with their ranges, steps and display scales, and
  :func:`slider_design`, the design a set of slider values stands for (values snapped
  to the slider steps, as Save writes them);
- :func:`parse_typed`, the check of a value typed into a box (one message, nothing
  changed, when it is not a number in the slider's range);
- :class:`History`, undo with one drag counted as one step;
- :func:`map_view`, the map at the slider values as arrays ready to draw (region
  indices on a grid, boundary segments by criticality, the pitchfork, labels, the
  stable interval at the design's T_C');
- :func:`info_lines`, the text panel;
- :func:`tuned_design` and :func:`tuned_toml`, what Save design writes;
- :func:`fold_key`, :func:`fold_job` and :func:`fold_segments`, the optional curves of
  cycle bifurcations (which sliders they depend on, the job that computes them in
  another process, their pieces to draw).

Nothing here draws, and nothing here imports a widget toolkit.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from workbench.bifurcation.maps import bifurcation_map
from workbench.bifurcation.normal_form import criticality_runs
from workbench.constants import KNOT
from workbench.errors import InputError
from workbench.linear.crossings import find_crossings
from workbench.model.design import Design

__all__ = ["SLIDERS", "History", "MapView", "fold_job", "fold_key", "fold_segments", "info_lines", "map_view",
           "parse_typed", "same_map", "slider_design", "stale_view", "tuned_design", "tuned_toml"]

#: The kinds of curves of cycle bifurcations a tuner draws (fold of cycles, period
#: doubling, torus), in the order of their key.
FOLD_KINDS = ("LPC", "PD", "NS")

#: key, label, lo, hi, step, scale (slider value = scale x design value)
SLIDERS = (("alpha", "alpha", 0.0, 1.0, 0.01, 1.0), ("z_GB", "z_GB (cm)", 0.5, 25.0, 0.1, 100.0),
           ("T_C", "T_C'", 0.5, 30.0, 0.01, 1.0), ("U0", "U0 (m/s)", 0.3, 6.0, 0.01, 1.0))


def _spec(key: str) -> tuple:
    try:
        return next(s for s in SLIDERS if s[0] == key)
    except StopIteration:
        raise InputError(f"no slider {key!r}; the sliders are {', '.join(s[0] for s in SLIDERS)}",
                         source="tuner") from None


def slider_range(design: Design, key: str) -> tuple[float, float]:
    """(lo, hi) of a slider for this design (alpha stays 0 without bow planes)."""
    _k, _label, lo, hi, step, _scale = _spec(key)
    if key == "alpha" and not design.vehicle.has_bow_planes:
        hi = lo + step
    return lo, hi


def slider_value(design: Design, key: str) -> float:
    """The slider position (display units, clipped to its range) that shows ``design``."""
    _k, _label, _lo, _hi, _step, scale = _spec(key)
    return float(np.clip(getattr(design, key) * scale, *slider_range(design, key)))


def slider_design(base: Design, values: dict) -> Design:
    """The design the sliders show: ``base`` with each slider value (display units: z_GB
    in cm) snapped to its step and converted to design units (alpha 0 without bow planes).

    Parameters
    ----------
    base : Design
        The starting design (everything the sliders do not set).
    values : dict
        Slider key -> value in the slider's display units.

    Returns
    -------
    Design
        The design Save writes.
    """
    out = {}
    for key, v in values.items():
        _k, _label, _lo, _hi, step, scale = _spec(key)
        decimals = max(0, int(round(-math.log10(step))))
        out[key] = round(round(round(float(v) / step) * step, decimals) / scale, 6)
    if not base.vehicle.has_bow_planes and "alpha" in out:
        out["alpha"] = 0.0
    return base.with_(**out)


def parse_typed(key: str, text: str, design: Design | None = None) -> float:
    """A value typed into a slider's box, checked: the number in display units.

    Parameters
    ----------
    key : str
        The slider.
    text : str
        What was typed.
    design : Design, optional
        The design (its vehicle decides alpha's range).

    Returns
    -------
    float
        The value, within the slider's range.

    Raises
    ------
    InputError
        One line, naming the slider, the text and the range, when it is not a number in
        the range.
    """
    _k, label, lo, hi, _step, _scale = _spec(key)
    if design is not None:
        lo, hi = slider_range(design, key)
    try:
        v = float(str(text).strip())
    except ValueError:
        v = None
    if v is None or not math.isfinite(v) or not lo <= v <= hi:
        raise InputError(f"{label}: {str(text).strip()!r} is not a number from {lo:g} to {hi:g}")
    return v


class History:
    """Undo for a tuner: the states (slider key -> design value) it went through, a drag
    of one slider (moves less than ``merge_s`` apart) counted as one step.

    Parameters
    ----------
    merge_s : float
        Moves of one slider closer than this (s) are one step.
    """

    def __init__(self, merge_s: float = 1.0):
        self.states: list[dict] = []
        self.merge_s = merge_s
        self._last = (None, 0.0)

    def push(self, state: dict, key=None, now: float | None = None) -> None:
        """Record ``state`` after a change by ``key`` (a slider key, or None)."""
        if self.states and self.states[-1] == state:
            return
        now = time.monotonic() if now is None else now
        last_key, last_t = self._last
        if key is not None and key == last_key and now - last_t < self.merge_s and len(self.states) > 1:
            self.states[-1] = dict(state)  # one drag is one step of the history
        else:
            self.states.append(dict(state))
        self._last = (key, now)

    def undo(self) -> dict | None:
        """The state before the last change (and forget the last), or None."""
        if len(self.states) < 2:
            return None
        self.states.pop()
        self._last = (None, 0.0)
        return dict(self.states[-1])


def design_state(design: Design) -> dict:
    """The tuned values of a design (slider key -> design value)."""
    return {key: getattr(design, key) for key, *_ in SLIDERS}


@dataclass(frozen=True)
class MapView:
    """The map at the slider values, as arrays ready to draw.

    Attributes
    ----------
    design : Design
    bmap : BifurcationMap
    u : numpy.ndarray
        U/U0 of the region grid's columns.
    T : numpy.ndarray
        T_C' of its rows.
    regions : numpy.ndarray (len(T), len(u)), int
        Region index per cell (:data:`workbench.presentation.plots.REGION_ORDER`).
    segments : dict
        Criticality ("supercritical", "subcritical", None) -> list of (n, 2) arrays,
        the Hopf curves' runs of one criticality as polylines in (U/U0, T_C').
    pitchfork : tuple
        (U/U0 list, T_C' list) of the pitchfork curve (empty without one).
    labels : tuple
        (label, U/U0, T_C') of each boundary, at its highest T_C'.
    interval : tuple or None
        The verified stable interval in U/U0 at the design's T_C' (None ends: the
        window's edge), or None with ``reason``.
    reason : str or None
    compute_s : float
        Seconds it took.
    stale : bool
        The map (everything but ``interval`` and ``reason``) is that of another design,
        shown until the design's own is ready (:func:`stale_view`); the interval is the
        design's own, exact.
    """

    design: Design
    bmap: object
    u: np.ndarray
    T: np.ndarray
    regions: np.ndarray
    segments: dict
    pitchfork: tuple
    labels: tuple
    interval: tuple | None
    reason: str | None
    compute_s: float
    stale: bool = False

    def interval_line(self) -> tuple[list, list]:
        """(U/U0, T_C') of the stable interval's line (empty if none)."""
        if self.interval is None:
            return [], []
        d = self.design
        lo, hi = self.interval
        lo = d.u_ratio_range[0] if lo is None else lo
        hi = d.u_ratio_range[1] if hi is None else hi
        return [lo, hi], [d.T_C, d.T_C]


def map_view(design: Design, *, levels: int = 64, u_samples: int = 800, rows_per_level: int = 4,
             previous: MapView | None = None) -> MapView:
    """The map of ``design`` with exact region edges, its boundaries by criticality and
    the stable interval at its T_C' (what a tuner draws after a move).

    Parameters
    ----------
    design : Design
        The design at the slider values.
    levels : int
        T_C' levels of the map.
    u_samples : int
        Columns of the region grid across the window in U/U0.
    rows_per_level : int
        Rows of the region grid per T_C' level (edges interpolated between levels).
    previous : MapView, optional
        The view shown before.  Where ``design`` differs from its design in T_C' alone,
        its map is kept (the map spans every T_C' of the window and does not depend on
        the design's own) and only the stable interval at the new T_C' is computed.

    Returns
    -------
    MapView

    Raises
    ------
    InputError
        Where the design has no map (for example U0 at the reversal speed).
    """
    t0 = time.perf_counter()
    cs = find_crossings(design)
    if previous is not None and same_map(previous, design, levels=levels, u_samples=u_samples):
        return replace(previous, design=design, interval=cs.stable_interval(), reason=cs.stability.reason,
                       compute_s=time.perf_counter() - t0)
    bmap = bifurcation_map(design, levels=levels, strips=True, strip_halvings=12)
    Tl = np.asarray(bmap.T_C_levels, dtype=float)
    u = np.linspace(*design.u_ratio_range, u_samples)
    T = np.linspace(Tl[0], Tl[-1], rows_per_level * (len(Tl) - 1) + 1) if len(Tl) > 1 else Tl
    regions = np.asarray(bmap.strips.sample(u, T), dtype=int)
    segs: dict = {"supercritical": [], "subcritical": [], None: []}
    pf: tuple = ([], [])
    labels = []
    for b in bmap.boundaries:
        if b.kind == "pitchfork":
            pf = (list(map(float, b.u_ratio)), list(map(float, b.T_C)))
        else:
            pts = np.column_stack([b.u_ratio, b.T_C])
            if b.l1 is None:  # a map computed without l1: criticality unknown
                segs[None].append(pts)
            else:  # one polyline per run of one criticality (a page draws a few paths, not hundreds)
                for i, j, crit in criticality_runs(b.l1):
                    if j > i:
                        segs[crit].append(pts[i:j + 1])
        i = int(np.argmax(b.T_C))
        labels.append((b.label, float(b.u_ratio[i]), float(b.T_C[i])))
    return MapView(design=design, bmap=bmap, u=u, T=T, regions=regions, segments=segs, pitchfork=pf,
                   labels=tuple(labels), interval=cs.stable_interval(), reason=cs.stability.reason,
                   compute_s=time.perf_counter() - t0)


def same_map(view: MapView, design: Design, *, levels: int = 64, u_samples: int = 800) -> bool:
    """Whether ``view``'s map is the map of ``design`` (the two differ in T_C' at most,
    the view is not stale, and it has these levels and columns).

    Parameters
    ----------
    view : MapView
        The view shown.
    design : Design
        The design at the slider values.
    levels, u_samples : int
        As :func:`map_view`.

    Returns
    -------
    bool
    """
    return (not view.stale and len(view.bmap.T_C_levels) == levels and len(view.u) == u_samples
            and replace(view.design, T_C=design.T_C) == design)


def stale_view(previous: MapView, design: Design) -> MapView:
    """What a tuner shows the moment a slider moves the map: the old map, marked stale,
    with the new design's own exact stable interval (find_crossings, 10-20 ms against
    the map's 100-300 ms), until :func:`map_view` has the new map.

    Parameters
    ----------
    previous : MapView
        The view shown.
    design : Design
        The design at the new slider values.

    Returns
    -------
    MapView
        ``stale`` True.

    Raises
    ------
    InputError
        Where the design has no closed loop to analyse (as :func:`map_view`).
    """
    t0 = time.perf_counter()
    cs = find_crossings(design)
    return replace(previous, design=design, interval=cs.stable_interval(), reason=cs.stability.reason,
                   compute_s=time.perf_counter() - t0, stale=True)


def info_lines(design: Design, interval, reason, readout=None) -> list[str]:
    """The tuner's text panel: the design's stable interval (U/U0, m/s, kn) and the
    clicked point's readout.

    Parameters
    ----------
    design : Design
        The design at the slider values.
    interval : tuple or None
        The stable interval in U/U0 (None ends: the window's edge).
    reason : str or None
        Why there is none, when ``interval`` is None.
    readout : PointReadout, optional
        The clicked point's readout.

    Returns
    -------
    list of str
    """
    if interval is None:
        where = f"no stable interval ({reason})"
    else:
        lo, hi = interval

        def end(u):
            return "edge" if u is None else f"{u:.4f} ({u * design.U0:.2f} m/s, {u * design.U0 / KNOT:.1f} kn)"

        where = f"stable for U/U0 from {end(lo)}\n  to {end(hi)}"
    lines = [f"T_C' = {design.T_C:.3g}, U0 = {design.U0:.3g} m/s ({design.U0 / KNOT:.2f} kn):", f"  {where}"]
    if readout is not None:
        lines += ["", "clicked point:"] + ["  " + x for x in readout.text().splitlines()]
    return lines


def tuned_design(base: Design, design: Design, tool: str = "workbench tune") -> Design:
    """``design`` named and described as tuned from ``base`` (what Save design writes).

    Parameters
    ----------
    base : Design
        The design the tuner started from.
    design : Design
        The design the sliders show.
    tool : str
        The front end, named in the description.

    Returns
    -------
    Design
    """
    planes = "stern planes only" if design.alpha == 0 else f"bow and stern planes, alpha = {design.alpha:g}"
    return replace(design, name=f"{base.name}-tuned",
                   description=(f"{base.name} tuned with {tool}: {planes}, z_GB = {100 * design.z_GB:g} cm, "
                                f"T_C' = {design.T_C:g}, U0 = {design.U0:g} m/s"))


def tuned_toml(base: Design, design: Design, path=None, tool: str = "workbench tune") -> str:
    """The design file Save design writes (loads back to the shown state).

    Parameters
    ----------
    base, design : Design
        As for :func:`tuned_design`.
    path : path, optional
        Where it will be written (relative vehicle paths are rebased onto its folder).
    tool : str
        The front end.

    Returns
    -------
    str
        TOML text.
    """
    return tuned_design(base, design, tool).to_toml(f"Tuned with `{tool}` from {base.source}.", path=path)


def fold_key(design: Design) -> tuple[float, float, float]:
    """What the curves of cycle bifurcations depend on among the sliders: (alpha, z_GB
    (m), U0 (m/s)).  They span every T_C' of the window, so a T_C' move keeps them.

    Parameters
    ----------
    design : Design
        The design at the slider values.

    Returns
    -------
    tuple of float
    """
    return (design.alpha, design.z_GB, design.U0)


def fold_job(design: Design):
    """The computation of the design's curves of cycle bifurcations, to run in another
    process (seconds to tens of seconds): ``fn(*args, **kwargs)`` returns a FoldAtlas.

    Parameters
    ----------
    design : Design
        Not a gain schedule (its atlas is not built).

    Returns
    -------
    (callable, tuple, dict)

    Raises
    ------
    InputError
        For a gain schedule.
    """
    from workbench.bifurcation.atlas import _default_levels, fold_atlas

    if design.gain_schedule is not None:
        raise InputError("fold-of-cycles curves: not computed for a gain schedule")
    return fold_atlas, (design,), {"scan_levels": _default_levels(design, own=False)}


def fold_segments(atlas) -> dict[str, list[np.ndarray]]:
    """The curves of a FoldAtlas to draw: {kind: [array (n, 2) of (U/U0, T_C')]} for
    each of :data:`FOLD_KINDS` (an empty list where there is none; ``atlas`` None: all
    empty).

    Parameters
    ----------
    atlas : FoldAtlas or None
        The atlas of :func:`~workbench.bifurcation.atlas.fold_atlas`, or None (nothing).

    Returns
    -------
    dict
    """
    curves = atlas.all_curves if atlas is not None else ()
    return {kind: [np.column_stack([c.u_ratio, c.T_C]) for c in curves if c.kind == kind] for kind in FOLD_KINDS}


def worker_pool(max_workers: int, start: str | None = "forkserver"):
    """Worker processes for a tuner's background work (maps, fold curves), ignoring
    ctrl+c and ending by themselves when the tuner's process has gone.

    Parameters
    ----------
    max_workers : int
        Number of processes.
    start : str or None
        multiprocessing's start method: "forkserver" for a server or a kernel (they have
        threads, and a fork of a threaded process can deadlock), None for the platform's
        default (the Tk tuner, which a user's script without a ``__main__`` guard may
        start).

    Returns
    -------
    concurrent.futures.ProcessPoolExecutor
    """
    import multiprocessing
    import os
    from concurrent.futures import ProcessPoolExecutor

    ctx = multiprocessing.get_context(start) if start else None
    return ProcessPoolExecutor(max_workers=max_workers, mp_context=ctx, initializer=ignore_interrupts,
                               initargs=(os.getpid(),))


def ignore_interrupts(server_pid: int | None = None) -> None:
    """A worker process's start: ctrl+c in the terminal is the server's to handle (it
    stops the workers in order); the workers themselves ignore it, and end on their own
    once the server has gone however it went (``kill -9`` too).

    Parameters
    ----------
    server_pid : int, optional
        The process the worker serves (watched every second).
    """
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if server_pid is not None:
        import threading

        threading.Thread(target=_exit_without, args=(server_pid,), daemon=True, name="server-watch").start()


def _exit_without(pid: int, every: float = 1.0) -> None:
    """End this process when process ``pid`` has ended."""
    import os
    import time

    while _alive(pid):
        time.sleep(every)
    os._exit(0)


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs (a zombie, ended but not yet reaped by its parent,
    does not)."""
    import os

    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # there, under another user
        return True
    try:
        with open(f"/proc/{pid}/stat") as f:
            state = f.read().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):  # no /proc: os.kill's answer
        return True
    return state not in ("Z", "X")


def warm() -> None:
    """Nothing: run once in a worker process so that it has imported this module (and
    the numerical core) before its first map."""
