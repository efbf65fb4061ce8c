"""JupyterLab on a loopback port serving a one-cell notebook, for the benchmarks and the
notebook tuner's test (``tests/test_notebook_tuner.py`` loads this file by its path).

One place starts and stops it: a free port on 127.0.0.1, a token, no update checks or
news (no network), the notebook written into a folder of the caller's, and the server
terminated (killed if it does not stop within 20 s) on the way out, error or not.
"""

from __future__ import annotations

import contextlib
import json
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path


def free_port() -> int:
    """A free TCP port on 127.0.0.1."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_port(port: int, timeout: float = 60.0) -> bool:
    """Wait until something listens on 127.0.0.1:``port`` (True) or ``timeout`` s pass."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.2).close()
            return True
        except OSError:
            time.sleep(0.2)
    return False


def notebook(source: list[str]) -> dict:
    """A notebook (nbformat 4) whose one code cell is ``source`` (lines)."""
    return {"cells": [{"cell_type": "code", "id": "tuner", "metadata": {}, "execution_count": None,
                       "outputs": [], "source": source}],
            "metadata": {"kernelspec": {"name": "python3", "display_name": "Python 3", "language": "python"}},
            "nbformat": 4, "nbformat_minor": 5}


@contextlib.contextmanager
def jupyterlab(folder: Path, source: list[str], *, token: str = "wb", name: str = "tuner.ipynb",
               start_timeout: float = 60.0) -> Iterator[str]:
    """Run JupyterLab in ``folder`` with a notebook ``name`` whose cell is ``source``;
    yield the notebook's URL (token included) once the port answers."""
    (folder / name).write_text(json.dumps(notebook(source)))
    port = free_port()
    proc = subprocess.Popen([sys.executable, "-m", "jupyterlab", "--no-browser", f"--port={port}",
                             "--ServerApp.ip=127.0.0.1", f"--IdentityProvider.token={token}", "--allow-root",
                             f"--ServerApp.root_dir={folder}", "--LabApp.news_url=",
                             "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        wait_port(port, start_timeout)
        yield f"http://127.0.0.1:{port}/lab/tree/{name}?token={token}"
    finally:
        proc.terminate()
        try:
            proc.wait(20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
