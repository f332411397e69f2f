"""Start the graph's nodes as processes, watch them, and stop them without leaving orphans.

Each process writes its output to ``<log_dir>/<name>.log``. Stopping is SIGINT (a ROS node's
clean shutdown), then SIGTERM, then SIGKILL, each after its timeout. On Linux every child
also gets SIGTERM from the kernel if the supervisor itself dies (PR_SET_PDEATHSIG), so even
a killed bringup leaves no orphan behind.
"""

from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

_PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:  # runs in the child between fork and exec
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)
    except OSError:
        pass  # not Linux: the supervisor's own stop() is then the only guard


def _fifo(priority: int) -> Callable[[], None]:
    """A child set-up that also asks for SCHED_FIFO at ``priority`` (1-99) before the exec,
    so that every thread the process makes (its DDS threads too) inherits it. Refused (no
    CAP_SYS_NICE, no rtprio limit), the child runs as it would have: the caller checks."""

    def setup() -> None:
        _die_with_parent()
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        except OSError:
            pass

    return setup


def runs_fifo(pid: int) -> bool:
    """Whether process ``pid`` runs under SCHED_FIFO."""
    try:
        return os.sched_getscheduler(pid) == os.SCHED_FIFO
    except OSError:
        return False


@dataclass
class Child:
    name: str
    argv: list[str]
    process: subprocess.Popen
    log_path: Path


class Supervisor:
    def __init__(self, log_dir: Path) -> None:
        self.log_dir = Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.children: dict[str, Child] = {}

    def start(
        self, name: str, argv: list[str], env: dict[str, str] | None = None, fifo_priority: int = 0
    ) -> Child:
        """Start ``name``; with ``fifo_priority`` (1-99) it is asked to run SCHED_FIFO."""
        log_path = self.log_dir / f"{name}.log"
        with log_path.open("wb") as log:
            process = subprocess.Popen(
                argv,
                stdout=log,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
                env=env,
                preexec_fn=_fifo(fifo_priority) if fifo_priority else _die_with_parent,
                # Its own process group: a terminal's Ctrl-C reaches the bringup only, which
                # then stops the nodes in order (the recorder last) or, interactively, ends
                # the session with its summary.
                process_group=0,
            )
        child = Child(name, argv, process, log_path)
        self.children[name] = child
        return child

    def dead(self) -> list[tuple[str, int]]:
        """Children that have exited, with their return codes."""
        return [
            (c.name, c.process.returncode)
            for c in self.children.values()
            if c.process.poll() is not None
        ]

    def last_lines(self, name: str, n: int = 15) -> str:
        path = self.children[name].log_path
        if not path.exists():
            return ""
        with path.open("r", errors="replace") as f:
            return "".join(deque(f, maxlen=n))

    def stop(
        self, names: list[str] | None = None, timeouts: tuple[float, float, float] = (5.0, 3.0, 2.0)
    ) -> dict[str, int]:
        """Stop the named children (all by default); return their exit codes."""
        targets = [self.children[n] for n in (names or list(self.children))]
        for sig, timeout in zip(
            (signal.SIGINT, signal.SIGTERM, signal.SIGKILL), timeouts, strict=True
        ):
            alive = [c for c in targets if c.process.poll() is None]
            if not alive:
                break
            for c in alive:
                try:
                    c.process.send_signal(sig)
                except ProcessLookupError:
                    pass
            deadline = time.monotonic() + timeout
            for c in alive:
                try:
                    c.process.wait(timeout=max(0.0, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    pass
        return {c.name: c.process.returncode for c in targets}

    def pids(self) -> dict[str, int]:
        return {c.name: c.process.pid for c in self.children.values()}


def pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    # A zombie is not running any more; it only waits for its parent to reap it.
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False
