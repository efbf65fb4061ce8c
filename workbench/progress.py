"""The one progress bar of the package: a line on standard error, on a terminal only.

Long computations (the report, sweeps, tolerance ensembles, the loss and fold maps,
comparisons with tolerance) take an optional ``progress`` object and call its
:meth:`Progress.step` (a labelled stage) or :meth:`Progress.add` (a count of items);
the CLI passes one, enabled only when standard error is a terminal, so nothing is
printed when the output is piped or captured.  The numerical code never prints.

With the environment variable ``WORKBENCH_PROGRESS=lines`` an enabled bar writes one
line per change instead, ``progress <n>/<total> <label>``, whether or not standard
error is a terminal: what a program that runs ``workbench report`` and shows its own
progress (``workbench serve``'s Write report) reads.
"""

from __future__ import annotations

import os
import sys
import time

__all__ = ["Progress", "NO_PROGRESS", "LINES_ENV", "parse_line"]

#: The environment variable that switches an enabled bar to one line per change.
LINES_ENV = "WORKBENCH_PROGRESS"


def parse_line(line: str) -> tuple[int, int, str] | None:
    """(n, total, label) of a ``progress <n>/<total> <label>`` line (:data:`LINES_ENV`),
    None for any other line.

    Parameters
    ----------
    line : str
        One line of standard error.

    Returns
    -------
    (int, int, str) or None
    """
    head, _, rest = line.strip().partition(" ")
    count, _, label = rest.partition(" ")
    n, _, total = count.partition("/")
    if head != "progress" or not (n.isdigit() and total.isdigit()):
        return None
    return int(n), int(total), label.strip()


class Progress:
    """``[#####.....] 3/10 label`` with, for counted items, the rate and time left.

    Parameters
    ----------
    total : int
        Steps or items in all.
    enabled : bool
        Draw at all (and only if standard error is a terminal).
    unit : str, optional
        The name of counted items (``"cases"``); with it the bar shows a rate and the
        time left.
    stream : file, optional
        Where to draw (default standard error).
    """

    def __init__(self, total: int, enabled: bool = True, *, unit: str | None = None, stream=None):
        self.stream = stream or sys.stderr
        self.total, self.n, self.unit = max(int(total), 0), 0, unit
        self.t0 = self.last = time.perf_counter()
        self.last = 0.0
        isatty = getattr(self.stream, "isatty", None)
        self.lines = os.environ.get(LINES_ENV, "") == "lines"
        self.enabled = bool(enabled and (self.lines or (isatty is not None and isatty())))
        self.label = ""

    def begin(self, total: int, label: str = "") -> None:
        """Start counting ``total`` steps or items afresh (for a computation that only
        knows its size once it has begun)."""
        self.total, self.n, self.label = max(int(total), 0), 0, label
        self.t0 = time.perf_counter()
        if self.enabled and self.total:
            self._draw()

    def _draw(self) -> None:
        if self.total <= 0:
            return
        if self.lines:
            self.stream.write(f"progress {min(self.n, self.total)}/{self.total} {self.label}".rstrip() + "\n")
            self.stream.flush()
            return
        done = int(30 * min(self.n, self.total) / self.total)
        text = f"\r[{'#' * done}{'.' * (30 - done)}] {self.n}/{self.total}"
        if self.unit:
            now = time.perf_counter()
            rate = self.n / max(now - self.t0, 1e-9)
            left = (self.total - self.n) / rate if rate > 0 else float("inf")
            text += f" {self.unit}, {rate:.0f}/s, {left:.0f} s left"
        if self.label:
            text += f" {self.label:<40}"
        self.stream.write(text + "   ")
        self.stream.flush()

    def step(self, label: str = "") -> None:
        """One more step done (or begun), named ``label``."""
        self.n += 1
        self.label = label
        if self.enabled:
            self._draw()

    def add(self, k: int, label: str | None = None) -> None:
        """``k`` more items done; redrawn at most five times a second."""
        self.n += k
        if label is not None:
            self.label = label
        now = time.perf_counter()
        if not self.enabled or (now - self.last < 0.2 and self.n < self.total):
            return
        self.last = now
        self._draw()

    def close(self) -> None:
        """End the line (if anything was drawn)."""
        if self.enabled:
            if not self.lines:
                self.stream.write("\n")
                self.stream.flush()
            self.enabled = False


class _Nothing(Progress):
    """A progress object that never draws (the default of the numerical functions)."""

    def __init__(self):
        super().__init__(0, False)


#: Pass-through progress for callers that give none.
NO_PROGRESS = _Nothing()
