"""A run killed partway, for the resume tests: start `run.py`, wait for a checkpoint's record,
SIGKILL it (no clean-up of any kind, as a crash or a scheduler's kill leaves it)."""
from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path


def kill_after(cmd: list[str], record: Path, timeout_s: float = 300.0, poll_s: float = 0.02) -> None:
    """Run cmd until `record` exists, then SIGKILL it and wait for it to end; fails if the run
    ends first or takes longer than timeout_s to write the record."""
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + timeout_s
    while not record.exists():
        assert proc.poll() is None and time.time() < deadline, f"{record.name} never written by a live run"
        time.sleep(poll_s)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
