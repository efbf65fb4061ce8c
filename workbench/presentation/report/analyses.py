"""The report's analyses: everything its pages show, computed before any page is drawn
(the quick ones here, the long ones on two worker processes where the machine has them)."""

from __future__ import annotations

import os
from dataclasses import dataclass, field, replace

import numpy as np

from workbench.constants import RUN_DURATION
from workbench.model.design import Design
from workbench.paper.settings import REPORT_FULL, REPORT_QUICK, RunSettings
from workbench.progress import Progress  # noqa: F401 - the report's bar (and the name the tests use)

# ----------------------------------------------------------------------------------------
# analysis: everything the pages show, computed before any page is drawn


@dataclass
class ReportData:
    """The results a report draws (see :func:`compute`)."""

    designs: list
    quick: bool
    cs: object = None
    nfs: tuple = ()
    gains: tuple = ()  # the first design's gains (design_gains) and closed-loop poles at U0
    poles: tuple = ()  # as designed (all states fed back, planes at once)
    loop_poles: tuple = ()  # the loop's own at U0 when a servo or an observer adds states (else ())
    speed: object = None
    loop_margins: object = None  # the first design's loop margins at the plane input (linear.loop_margins)
    tc: object = None
    sensitivity: object = None
    robust: object = None  # the robustness proof over the coefficient bands (linear.robust)
    maps: list = field(default_factory=list)
    sweep: object = None
    tables: object = None
    histories: list = field(default_factory=list)  # (label, u, T, SimulationResult, why)
    amplitude: object = None
    tolerance: object = None
    studies: list = field(default_factory=list)
    summaries: tuple = ()  # several designs: their comparison rows (synthesis.compare)
    compare_tolerance: dict = field(default_factory=dict)  # design name -> DisturbanceTolerance.smallest()
    envelopes: dict = field(default_factory=dict)  # several designs: design name -> compare.envelope_summary
    folds: object = None  # report --folds: the fold-of-cycles curves (bifurcation.atlas.FoldAtlas)
    pages: dict = field(default_factory=dict)  # page title -> its number in this report
    _pending: dict = field(default_factory=dict, repr=False)  # task name -> Future

    @property
    def design(self) -> Design:
        return self.designs[0]

    def wait(self, *names: str) -> "ReportData":
        """Wait for the named long analyses (all, by default) and fill their fields.

        Names: ``tables``, ``amplitude``, ``tolerance`` (its unstable cycles come from
        the amplitude's branches), ``margins`` (``tc``, the T_C' margins),
        ``sensitivity``, ``robust``, ``histories``, ``studies``, ``folds`` (asked for only).
        """
        names = names or ("tables", "amplitude", "tolerance", "margins", "sensitivity", "robust", "histories",
                          "studies", "compare_tolerance", "envelopes", "folds")
        for name in names:
            if name == "envelopes":
                for k in [k for k in self._pending if k.startswith("envelope:")]:
                    self.envelopes[self.designs[int(k.split(":")[1])].name] = self._pending.pop(k).result()
                continue
            if name == "studies":
                keys = [k for k in self._pending if k.startswith("study:")]
                if keys:
                    self.studies = [self._pending.pop(k).result() for k in keys]
                continue
            if name == "compare_tolerance":  # the first design's is page 8's own
                if self.tolerance is not None and not self.compare_tolerance:
                    self.compare_tolerance[self.design.name] = self.tolerance.smallest()
                for k in [k for k in self._pending if k.startswith("compare_tolerance:")]:
                    i = int(k.split(":")[1])
                    self.compare_tolerance[self.designs[i].name] = self._pending.pop(k).result().smallest()
                continue
            if name not in self._pending:
                continue
            if name == "tolerance":
                self.wait("amplitude")
            r = self._pending.pop(name).result()
            if name == "tolerance":
                self.tolerance = _with_cycles(r, self.amplitude.branches)
            elif name == "margins":  # T_C' below and above: two tasks
                above = self._pending.pop("margins:above").result()
                self.tc = replace(r, above=above.above)
            elif name == "sensitivity":
                self.sensitivity = r
            elif name == "robust":
                self.robust = r
            else:
                setattr(self, name, r)
        return self

    def page(self, title: str) -> str:
        """"page N" for the page of that title (its number follows the registry)."""
        return f"page {self.pages.get(title, '?')}"


def settings(quick: bool) -> RunSettings:
    """The run settings of the quick or the full report."""
    return REPORT_QUICK if quick else REPORT_FULL


def _task_tables(d, quick):
    from workbench.paper.verification import eigen_tables

    return eigen_tables(d, duration=settings(quick).table_duration)


def _task_amplitude(d, quick):
    from workbench.paper.verification import amplitude_response

    s = settings(quick)
    return amplitude_response(d, n_sim=s.amplitude_speeds, orbit_steps=s.amplitude_orbit_steps,
                              duration=s.amplitude_duration)


def _task_tolerance(d, quick):
    """The simulations only; the unstable cycles come from the amplitude task's branches.
    The speeds are :func:`~.analysis.tolerance.tolerance_speeds` over the stable ranges
    (U0 included, clustered toward each end), as for ``workbench tolerance``."""
    from workbench.timedomain.tolerance import disturbance_tolerance

    return disturbance_tolerance(d, n_speeds=settings(quick).tolerance_speeds, duration=RUN_DURATION, rounds=3,
                                 cycles=False)


def _task_envelope(d, robust: bool = False):
    """The design across the speed envelope (the comparison's envelope page), with the
    robustness proof over its bands for a design compared with the first (whose own
    proof is its robust page's)."""
    from workbench.synthesis.compare import _robust, envelope_summary

    return {**envelope_summary(d), **({"robust": _robust(d)} if robust else {})}


def _with_cycles(tol, branches):
    """The tolerance with each speed's smallest unstable cycle from the continued branches."""
    from dataclasses import replace

    pts = []
    for p in tol.points:
        amps = [q.amplitude["theta_deg"] for b in branches.branches for q in b.at(p.u_ratio) if not q.stable]
        pts.append(replace(p, unstable_cycle_theta_deg=min(amps) if amps else None))
    return replace(tol, points=tuple(pts))


def _task_histories(d, quick, cs, bmap):
    from workbench.model.family import family_gains_at
    from workbench.paper.verification import cycling_point
    from workbench.timedomain.simulate import simulate

    duration = settings(quick).history_duration
    lo, hi = cs.stable_interval() or (None, None)
    points = [("the design point", 1.0, d.T_C,
               "U0 at the design T_C'")]
    cyc = cycling_point(d, bmap)
    if cyc is not None:
        sup = [c for c in cs.crossings if c.kind == "hopf" and c.criticality == "supercritical"]
        if abs(cyc[1] - d.T_C) < 1e-9:  # the cycling point is on the design's own level
            why = "just past the supercritical Hopf point at the design T_C'"
        elif not sup:
            why = (f"at the design T_C' = {d.T_C:g} no Hopf crossing is supercritical, so the nearest point of the "
                   "map past a supercritical Hopf boundary with only one unstable pair is used")
        else:
            why = (f"at the design T_C' = {d.T_C:g} the supercritical Hopf point(s) at U/U0 "
                   f"{', '.join(f'{c.u_ratio:.4f}' for c in sup)} lie where another eigenvalue is already "
                   "unstable (no stable small cycle), so the nearest point of the map past a supercritical "
                   "Hopf boundary with only one unstable pair is used")
        points.append(("past the nearest supercritical Hopf point", cyc[0], cyc[1], why))
    if hi is not None:
        points.append((f"beyond the upper limit {hi:.3f}", min(hi + 0.05, d.u_ratio_range[1]), d.T_C,
                       "0.05 U0 past the upper limit"))
    return [(label, u, T, simulate(d, u, K=family_gains_at(d, T, u), duration=duration, max_extend=1.0, shorten=True),
             why) for label, u, T, why in points]


def _task_tc_margins(d, side):
    from workbench.linear.margins import tc_margins

    return tc_margins(d, sides=(side,))


def _task_sensitivity(d):
    from workbench.linear.margins import coefficient_sensitivity

    return coefficient_sensitivity(d)


def _task_robust(d):
    """The robustness proof over the vehicle file's bands, or the one line saying why
    there is none (no bands)."""
    from workbench.errors import InputError
    from workbench.linear.robust import robust_interval

    try:
        return robust_interval(d)
    except InputError as e:
        return str(e)


def _task_folds(d):
    """The fold-of-cycles curves of the design's map (report --folds)."""
    from workbench.bifurcation.atlas import fold_atlas

    return fold_atlas(d)


def _task_study(d, name, quick):
    from workbench.paper.studies import run_study

    return run_study(d, name, levels=settings(quick).study_levels)


def _executor():
    """Two forked worker processes where the machine has them; this process otherwise
    (the results are the same either way: every task is deterministic).  On an error or
    an interruption the tasks not yet started are cancelled, not waited for."""
    import multiprocessing as mp

    from workbench.synthesis.executors import ProcessExecutor, SerialExecutor

    serial = (os.environ.get("WORKBENCH_SERIAL") == "1" or (os.cpu_count() or 1) < 2
              or "fork" not in mp.get_all_start_methods())
    return SerialExecutor() if serial else ProcessExecutor(workers=2)


def _start(designs, quick: bool, ex, folds: bool = False) -> ReportData:
    """The quick analyses here, the long ones submitted to ``ex``: the report draws
    pages while the rest is computed (:meth:`ReportData.wait`); ``folds`` adds the
    fold-of-cycles curves of the first design's map."""
    from workbench.bifurcation.maps import bifurcation_map
    from workbench.bifurcation.normal_form import with_normal_forms
    from workbench.linear.crossings import find_crossings
    from workbench.linear.eigen import eigen_sweep
    from workbench.linear.loop_margins import loop_margins
    from workbench.linear.margins import speed_margins
    from workbench.model.loop import Loop

    designs = list(designs)
    d = designs[0]
    data = ReportData(designs=designs, quick=quick)
    lp = Loop.of(d)  # the model and the gains, built once for the quick analyses
    data.cs, data.nfs = with_normal_forms(find_crossings(lp))
    data.gains, data.poles = lp.K, tuple(lp.nominal_poles())
    if d.n_states > d.n_gains:  # a servo or an observer: the loop's poles are not the design's
        from workbench.linear.eigen import closed_loop_eigenvalues

        data.loop_poles = tuple(closed_loop_eigenvalues(lp, 1.0))
    data.speed = speed_margins(d, data.cs)
    # longest first, so that the two workers finish together; the map is computed here
    # meanwhile, and the histories (which need it) go last
    sub = data._pending
    if folds:  # the longest of all: first
        sub["folds"] = ex.submit(_task_folds, d)
    sub["amplitude"] = ex.submit(_task_amplitude, d, quick)
    sub["tolerance"] = ex.submit(_task_tolerance, d, quick)
    sub["margins"] = ex.submit(_task_tc_margins, d, "below")
    sub["margins:above"] = ex.submit(_task_tc_margins, d, "above")
    sub["sensitivity"] = ex.submit(_task_sensitivity, d)
    sub["robust"] = ex.submit(_task_robust, d)
    sub["tables"] = ex.submit(_task_tables, d, quick)
    for k, x in enumerate(designs[1:], start=1):  # the comparison page's tolerance of the others
        sub[f"compare_tolerance:{k}"] = ex.submit(_task_tolerance, x, quick)
    if len(designs) > 1:  # the envelope page
        for k, x in enumerate(designs):
            sub[f"envelope:{k}"] = ex.submit(_task_envelope, x, k > 0)
    data.maps = [bifurcation_map(x, T_C_range=d.T_C_range, u_ratio_range=d.u_ratio_range, codim2=True, strips=True)
                 for x in designs]
    if len(designs) > 1:
        from workbench.synthesis.compare import summarize

        data.summaries = tuple(summarize(x, m) for x, m in zip(designs, data.maps, strict=True))
    data.sweep = eigen_sweep(lp, np.linspace(*d.u_ratio_range, 2400))
    sub["histories"] = ex.submit(_task_histories, d, quick, data.cs, data.maps[0])
    for name in getattr(d, "report_studies", ()) or ():
        sub[f"study:{name}"] = ex.submit(_task_study, d, name, quick)
    data.loop_margins = loop_margins(d)  # here while the workers run the long tasks
    return data


def compute(designs, *, quick: bool = False) -> ReportData:
    """Every result the report shows, for ``designs`` (the first in detail).

    Parameters
    ----------
    designs : sequence of Design
    quick : bool
        Shorter simulations.
    """
    with _executor() as ex:
        data = _start(designs, quick, ex)
        data.wait()
    return data
