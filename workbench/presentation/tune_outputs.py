"""What the tuner starts and writes: the simulation at a clicked point (on a worker
thread on an interactive backend), the design file and the quick report (in a separate
process), with a busy message while they run and a poll of their results."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from workbench.linear.readout import point_readout
from workbench.model.family import family_gains_at
from workbench.presentation import tuner_core as core
from workbench.timedomain.simulate import simulate

__all__ = ["TunerOutputs"]


class TunerOutputs:
    """The tuner's simulations, saved designs and reports (mixed into :class:`~workbench.presentation.tune.Tuner`)."""

    def simulate_at(self, u_ratio: float, T_C: float):
        """Readout of (U/U0, T_C') and a simulation of the closed loop there; returns the
        simulation (None while it runs in the background)."""
        d = self.design
        self.readout = point_readout(d, u_ratio, T_C)
        self.last_click = (u_ratio, T_C)
        self.click_marker.set_data([u_ratio], [T_C])
        K = family_gains_at(d, T_C, u_ratio)  # a schedule's frozen at that speed
        if not self.background:
            r = simulate(d, u_ratio, K=K, duration=self.duration, max_extend=1.0, shorten=True)
            self._show_simulation(d, u_ratio, T_C, r)
            return r
        from concurrent.futures import ThreadPoolExecutor

        # show the readout and the busy state first, then start the run
        self.resp_line.set_data([], [])
        self._set_static(self.resp_title, f"simulating U/U0 = {u_ratio:.3f}, T_C' = {T_C:.3g} ...")
        self._info()
        self._redraw()
        self.fig.canvas.flush_events()
        pool = ThreadPoolExecutor(max_workers=1)
        fut = pool.submit(simulate, d, u_ratio, K=K, duration=self.duration, max_extend=1.0, shorten=True)
        pool.shutdown(wait=False)
        self._pending = ("simulation", fut, (d, u_ratio, T_C))
        self._start_polling()
        return None

    def _show_simulation(self, d, u_ratio, T_C, r) -> None:
        if d is not self.design:  # the design moved on while it ran: do not show it
            return
        self.last_simulation = r
        self.resp_line.set_data(r.t, np.degrees(r.x[0]))
        ax = self.ax_resp
        ax.set_xlim(float(r.t[0]), float(r.t[-1]) if len(r.t) > 1 else 1.0)
        y = np.degrees(r.x[0])
        span = float(np.max(np.abs(y))) if len(y) else 1.0
        ax.set_ylim(-1.05 * span - 1e-9, 1.05 * span + 1e-9)
        extra = f", period {r.period:.1f} s" if r.period else ""
        self.resp_title.set_text(f"U/U0 = {u_ratio:.3f}, T_C' = {T_C:.3g}: {r.outcome.replace('_', ' ')}{extra}")
        self._info()
        self.fig.canvas.draw_idle()  # new axis limits and ticks: one full redraw, then blits again

    def _start_polling(self) -> None:
        if self._timer is None:
            self._timer = self.fig.canvas.new_timer(interval=60)
            self._timer.add_callback(self._poll)
        self._timer.start()

    def _poll(self) -> None:
        folds_running = self._poll_folds() if hasattr(self, "_poll_folds") else False
        if self._pending is None:
            if not folds_running:
                self._timer.stop()
            return
        kind, job, extra = self._pending
        if kind == "simulation" and job.done():
            self._pending = None
            try:
                self._show_simulation(*extra, job.result())
            except Exception as exc:  # a simulation that fails says so, on screen
                self._say(f"simulation failed: {exc}", "error")
        elif kind == "report" and job.poll() is not None:
            self._pending = None
            path, tmpdir = extra
            err = job.stderr.read().decode(errors="replace").strip().splitlines() if job.stderr else []
            tmpdir.cleanup()
            if job.returncode == 0:
                self._say(f"report written to {path}", "ok")
            else:
                self._say(f"report failed: {err[-1] if err else 'exit status ' + str(job.returncode)}", "error")

    def wait(self, timeout: float = 600.0) -> None:
        """Finish a background simulation, report or set of fold curves now (for
        scripts and tests)."""
        t0 = time.monotonic()
        while self._pending is not None and time.monotonic() - t0 < timeout:
            kind, job, _ = self._pending
            if kind == "simulation":
                job.result(timeout=timeout)
            else:
                job.wait(timeout=timeout)
            self._poll()
        while getattr(self, "_fold_job", None) is not None and time.monotonic() - t0 < timeout:
            self._fold_job[0].result(timeout=timeout)
            self._poll_folds()

    def save(self, path=None, *, overwrite: bool = False) -> Path | None:
        """Write the current design as a design file (loads back to the shown state).

        An existing file is not replaced unless ``overwrite`` (from the button: a second
        click within 10 s); returns None when it was not written."""
        from workbench._atomic import atomic_write

        path = Path(path or self.save_path)
        if path.exists() and not overwrite:
            c = self._confirm
            if not (c and c[0] == path and time.monotonic() - c[1] < 10.0):
                self._confirm = (path, time.monotonic())
                self._say(f"{path} exists: press Save design again within 10 s to overwrite it", "busy")
                return None
        self._confirm = None
        path.parent.mkdir(parents=True, exist_ok=True)
        text = core.tuned_toml(self.base, self.design, path=path)
        atomic_write(path, lambda tmp: Path(tmp).write_text(text))
        self._say(f"design written to {path}", "ok")
        return path

    def write_report(self, path=None) -> Path | None:
        """Write a quick report of the current design (in a separate process on an
        interactive backend; returns None then, and the message says when it is done)."""
        path = Path(path or self.report_path)
        path.parent.mkdir(parents=True, exist_ok=True)
        if not self.background:
            from workbench.presentation.report import build_report

            build_report([self.design], path, quick=True, progress=False)
            self._say(f"report written to {path}", "ok")
            return path
        if self._pending is not None and self._pending[0] == "report":
            self._say("a report is already being written", "busy")
            return None
        import subprocess
        import sys
        import tempfile

        tmpdir = tempfile.TemporaryDirectory(prefix="workbench-tune-")
        src = Path(tmpdir.name) / f"{self.base.name}-tuned.toml"
        src.write_text(core.tuned_design(self.base, self.design).to_toml())
        proc = subprocess.Popen([sys.executable, "-m", "workbench", "report", str(src), "--quick", "--quiet",
                                 "-o", str(path.resolve())], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                cwd=str(Path.cwd()))
        self._pending = ("report", proc, (path, tmpdir))
        self._say(f"writing the report to {path} (about 10 s; the window stays usable) ...", "busy")
        self._start_polling()
        return None
