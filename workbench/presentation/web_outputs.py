"""What the web tuner's page takes away, and its simulations: a click's simulation on a
worker thread, Save design (a download), Write report (a quick report written by a
separate process, its progress shown, then downloaded) (mixed into
:class:`~workbench.presentation.web.WebTuner`)."""

from __future__ import annotations

import base64
import os
import shutil
import subprocess
import sys
import tempfile
import threading
from functools import partial
from pathlib import Path

import numpy as np

from workbench.presentation import tuner_core as core
from workbench.progress import LINES_ENV, parse_line

__all__: list[str] = []


class WebOutputs:
    """The web tuner's simulation and downloads (a mixin: uses the tuner's sources,
    design, say, _loop, _pool and _report state)."""

    def simulate_at(self, u_ratio: float, T_C: float) -> None:
        """Readout of (U/U0, T_C') now, and a simulation of the loop there on a worker
        thread (shown when it is done, unless the design has moved on)."""
        from workbench.linear.readout import point_readout
        from workbench.model.family import family_gains_at
        from workbench.timedomain.simulate import simulate

        d = self.design
        lo_u, hi_u = d.u_ratio_range
        lo_T, hi_T = d.T_C_range
        if not (lo_u <= u_ratio <= hi_u and lo_T <= T_C <= hi_T):
            self.say(f"U/U0 {u_ratio:.3g}, T_C' {T_C:.3g} is outside the map's window", "error")
            return
        self.readout = point_readout(d, u_ratio, T_C)
        self.src_click.data = dict(x=[u_ratio], y=[T_C])
        self.response.title.text = f"simulating U/U0 = {u_ratio:.3f}, T_C' = {T_C:.3g} ..."
        self.src_response.data = dict(t=[], theta=[])
        self._sim_status = "running ..."
        self._info()
        K = family_gains_at(d, T_C, u_ratio)
        gen = self._generation

        def run():
            try:
                r = simulate(d, u_ratio, K=K, duration=self.duration, max_extend=1.0, shorten=True)
            except Exception as exc:  # noqa: BLE001 - said in the page
                self._loop.soon(partial(self.say, f"simulation failed: {exc}", "error"))
                return
            self._loop.soon(partial(self._show_simulation, gen, u_ratio, T_C, r))

        self._pool.submit(run)

    def _show_simulation(self, gen, u_ratio, T_C, r) -> None:
        if gen != self._generation:  # the design moved on while it ran
            return
        self.last_simulation = r
        theta = np.degrees(r.x[0])
        self.src_response.data = dict(t=list(map(float, r.t)), theta=list(map(float, theta)))
        span = float(np.max(np.abs(theta))) if len(theta) else 1.0
        self.response.x_range.start, self.response.x_range.end = float(r.t[0]), float(max(r.t[-1], r.t[0] + 1e-9))
        self.response.y_range.start, self.response.y_range.end = -1.05 * span - 1e-9, 1.05 * span + 1e-9
        extra = f", period {r.period:.1f} s" if r.period else ""
        self.response.title.text = f"U/U0 = {u_ratio:.3f}, T_C' = {T_C:.3g}: {r.outcome.replace('_', ' ')}{extra}"
        self._sim_status = f"{r.outcome.replace('_', ' ')}{extra} ({r.t[-1]:.0f} s)"
        self._info()

    # -- what the page takes away ----------------------------------------------------------
    def _send(self, name: str, mime: str, payload: bytes) -> None:
        self._downloads += 1
        self.files.data = dict(name=[name], mime=[mime], b64=[base64.b64encode(payload).decode("ascii")],
                               n=[self._downloads])

    def save(self) -> str:
        """Download the current design as a design file (nothing is written on the server)."""
        text = core.tuned_toml(self.base, self.design, tool="workbench serve")
        name = f"{core.tuned_design(self.base, self.design).name}.toml"
        self._send(name, "application/toml", text.encode("utf-8"))
        self.say(f"design file {name} downloaded", "ok")
        return text

    def write_report(self) -> None:
        """Write a quick report of the current design in a separate process (about 10 s;
        the page stays usable, with its progress: the stage and its count) and download
        it when it is done."""
        if self._report is not None:
            self.say("a report is already being written", "busy")
            return
        folder = Path(tempfile.mkdtemp(prefix="workbench-serve-"))
        d = core.tuned_design(self.base, self.design, tool="workbench serve")
        src = folder / f"{d.name}.toml"
        src.write_text(d.to_toml())
        out = folder / f"{d.name}.pdf"
        env = dict(os.environ, **{LINES_ENV: "lines"})  # its progress bar as lines on stderr
        proc = subprocess.Popen([sys.executable, "-m", "workbench", "report", str(src), "--quick", "-o", str(out)],
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, cwd=str(folder), env=env,
                                text=True, errors="replace")
        lines: list[str] = []
        reader = threading.Thread(target=_collect, args=(proc.stderr, lines), daemon=True)
        reader.start()
        self._report = (proc, folder, out, lines, reader)
        self._report_shown = None
        self.say("writing the report (about 10 s; the page stays usable) ...", "busy")
        self._report_cb = self._loop.every(250, self._poll_report)

    def _poll_report(self) -> None:
        proc, folder, out, lines, reader = self._report
        if proc.poll() is None:
            prog = next((p for p in map(parse_line, reversed(lines[-20:])) if p is not None), None)
            if prog is not None and prog != self._report_shown:
                n, total, label = prog
                self._report_shown = prog
                self.say(f"writing the report: {label} ({n} of {total} steps, {100 * n // max(total, 1)} %)"
                         " ...", "busy")
            return
        reader.join(timeout=5.0)  # the rest of its stderr
        self._loop.cancel(self._report_cb)
        self._report_cb, self._report = None, None
        try:
            if proc.returncode == 0 and out.is_file():
                self._send(out.name, "application/pdf", out.read_bytes())
                self.say(f"report {out.name} downloaded", "ok")
            else:
                err = [ln.strip() for ln in lines if ln.strip() and parse_line(ln) is None]
                self.say(f"report failed: {err[-1] if err else 'exit status ' + str(proc.returncode)}", "error")
        finally:
            shutil.rmtree(folder, ignore_errors=True)


def _collect(stream, lines: list) -> None:
    """Append the lines of ``stream`` to ``lines`` as they come (a reader thread)."""
    for line in stream:
        lines.append(line)
