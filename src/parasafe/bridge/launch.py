"""Both halves of the bridge as processes on this machine (``parasafe run --bridge``): the twin
server and the controller, started, watched and stopped; their outputs stay in two directories
(the twin's ``twin.npz`` and ``twin.json``, the controller's flight recorder and ``control.json``)
for ``bridge.merge`` to join."""

from __future__ import annotations

import socket
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError
from .faults import BridgeFaults

READY = "parasafe serve-twin: listening on udp://"  # the line the twin prints once it listens
START_TIMEOUT_S = 120.0  # both processes build the scenario first: seconds, more on a busy machine


@dataclass
class Launched:
    twin_dir: Path
    control_dir: Path
    twin_status: int
    control_status: int | None  # None: killed by the fault injection (SIGKILL is its death)
    twin_stderr: str
    control_stderr: str


def _command(*args: str) -> list[str]:
    return [sys.executable, "-m", "parasafe", *args]


def _problem(stderr: Path) -> str:
    """The one-line error a process ended with (the CLI's "error: ..." line)."""
    lines = [line for line in stderr.read_text().splitlines() if line.strip()]
    return lines[-1].removeprefix("error: ") if lines else ""


def free_udp_port() -> int:
    """A UDP port on localhost that is free now (the twin binds it a moment later)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def launch(
    scenario: str,
    work: Path,
    faults: BridgeFaults,
    duration: float,
    cpu: int = -1,
    verbose: bool = False,
    stand_in: bool = False,
) -> Launched:
    """Run the twin server and the controller for ``scenario`` until both end (the twin after
    ``duration`` s, then it says goodbye). Both start at once (the controller repeats its hello
    until the twin listens). InputError with the failing process's one line when one of them
    rejects its input (exit status 2). ``stand_in``: the controller process runs the joint-PD
    stand-in cycle instead of the controller."""
    twin_dir, control_dir = work / "twin", work / "control"
    work.mkdir(parents=True, exist_ok=True)
    log_flag = ["--verbose"] if verbose else []
    port = free_udp_port()
    twin_args = ["serve-twin", scenario, "--port", str(port), "--out", str(twin_dir), "--seed", str(faults.seed)]
    twin_args += ["--duration", repr(duration)]
    twin_args += [a for spec in faults.specs if not spec.startswith("kill-controller") for a in ("--fault", spec)]
    control_args = ["control", scenario, "--robot", f"udp://127.0.0.1:{port}", "--out", str(control_dir)]
    control_args += ["--cpu", str(cpu), "--timeout", str(START_TIMEOUT_S)] + (["--stand-in"] if stand_in else [])
    if faults.kill_controller_s is not None:
        control_args += ["--die-at", repr(faults.kill_controller_s)]
    twin_err_path, control_err_path = work / "twin.stderr", work / "control.stderr"
    with open(twin_err_path, "w") as twin_err, open(control_err_path, "w") as control_err:
        twin = subprocess.Popen(_command(*twin_args, *log_flag), stdout=subprocess.DEVNULL, stderr=twin_err)
        control = subprocess.Popen(_command(*control_args, *log_flag), stdout=subprocess.DEVNULL, stderr=control_err)
        budget = START_TIMEOUT_S + duration + 30.0
        end = time.monotonic() + budget
        while twin.poll() is None or control.poll() is None:
            # bad input on one side: the other would wait for it in vain
            if twin.returncode == 2 and control.poll() is None:
                control.kill()
            if control.returncode == 2 and twin.poll() is None:
                twin.kill()
            if time.monotonic() > end:
                twin.kill()
                control.kill()
                raise InputError(f"the bridged run did not end within {budget:.0f} s")
            time.sleep(0.05)
    for proc, path in ((twin, twin_err_path), (control, control_err_path)):
        if proc.returncode == 2:
            raise InputError(_problem(path) or "bad input")
    killed = control.returncode == -9 and faults.kill_controller_s is not None
    return Launched(
        twin_dir,
        control_dir,
        twin.returncode,
        None if killed else control.returncode,
        twin_err_path.read_text(),
        control_err_path.read_text(),
    )
