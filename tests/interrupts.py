"""Test helper: run ``tfswalk`` in its own process group and interrupt it as Ctrl-C in a terminal does."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

TFSWALK = [sys.executable, "-m", "agent.cli"]


def interrupt_when(args: list[str], ready: Callable[[], bool], cwd: Path, limit_s: float = 120.0
                   ) -> subprocess.CompletedProcess[str]:
    """Run ``tfswalk ARGS`` in its own process group and send the group SIGINT (what Ctrl-C in a
    terminal does) once ``ready()``; the finished process with its output."""
    out, err = cwd / "stdout.txt", cwd / "stderr.txt"
    with open(out, "w") as fo, open(err, "w") as fe:
        proc = subprocess.Popen(TFSWALK + args, stdout=fo, stderr=fe, cwd=cwd, start_new_session=True, text=True)
        try:
            deadline = time.monotonic() + limit_s
            while proc.poll() is None and not ready() and time.monotonic() < deadline:
                time.sleep(0.05)
            assert proc.poll() is None, "it ended before the interrupt: " + err.read_text()
            os.killpg(proc.pid, signal.SIGINT)
            proc.wait(60)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
    return subprocess.CompletedProcess(args, proc.returncode, out.read_text(), err.read_text())
