"""A small supervisor that runs a process-compose file where process-compose is not installed.

It honours start order from ``depends_on`` (started, healthy through exec readiness probes,
completed, completed successfully), the probes' timeouts and ``failure_threshold`` (a process
whose probe fails that many times in a row is stopped as failed), ``availability.restart`` with
backoff and max_restarts (a process that has used them all stops the graph with its exit code),
``exit_on_end`` and ``exit_on_failure``; it prefixes every output line with the process name and
stops every process group on Ctrl-C, so no orphan survives.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from orchestrator.compose import Process, Project, variables, with_dependencies

POLL_S = 0.05
PR_SET_PDEATHSIG = 1  # from <linux/prctl.h>


@dataclass
class _Run:
    """A process's live state."""

    name: str
    spec: Process
    popen: subprocess.Popen[bytes] | None = None
    state: str = "pending"  # pending, running, ready, completed, failed, skipped
    exit_code: int | None = None
    restarts: int = 0
    probe_failures: int = 0
    next_start_s: float = 0.0
    next_probe_s: float = 0.0
    reader: threading.Thread | None = None


class Launcher:
    """Runs a compose project to completion or until stopped; ``run`` returns the exit code."""

    def __init__(
        self,
        project: Project,
        only: list[str] | None = None,
        exclude: list[str] | None = None,
        swaps: dict[str, str] | None = None,
        out: Callable[[str], None] | None = None,
    ) -> None:
        processes = {n: p for n, p in project.processes.items() if not p.disabled}
        unknown = set(only or []) | set(exclude or []) | set(swaps or {})
        unknown -= set(project.processes)
        if unknown:
            raise ValueError(f"no such process: {', '.join(sorted(unknown))}")
        if only:
            processes = {n: processes[n] for n in with_dependencies(processes, only)}
        for name in exclude or []:
            processes.pop(name, None)
        for name, command in (swaps or {}).items():
            processes[name] = processes[name].model_copy(update={"command": command})
        self._check_acyclic(processes)
        # children find this interpreter's `visuomotor` even when the venv is not activated
        path = os.pathsep.join((os.path.dirname(sys.executable), os.environ.get("PATH", "")))
        self.env = dict(os.environ, PATH=path, **variables(project.environment))
        self.runs = {name: _Run(name, spec) for name, spec in processes.items()}
        self.stop_event = threading.Event()
        self._out = out or _print
        self._lock = threading.Lock()

    @staticmethod
    def _check_acyclic(processes: dict[str, Process]) -> None:
        seen: dict[str, int] = {}

        def visit(name: str) -> None:
            if seen.get(name) == 1:
                raise ValueError(f"dependency cycle through {name}")
            if seen.get(name) == 2 or name not in processes:
                return
            seen[name] = 1
            for dep in processes[name].depends_on:
                visit(dep)
            seen[name] = 2

        for name in processes:
            visit(name)

    # -- the loop ---------------------------------------------------------------------------
    def run(self) -> int:
        """Supervise until everything has ended, a process ends the project, or ``stop``."""
        try:
            while not self.stop_event.is_set():
                verdict = self._tick(time.monotonic())
                if verdict is not None:
                    return verdict
                time.sleep(POLL_S)
            return 0
        finally:
            self.shutdown()

    def stop(self) -> None:
        self.stop_event.set()

    def _tick(self, now: float) -> int | None:
        for run in self.runs.values():
            if run.state == "pending" and now >= run.next_start_s:
                gate = self._gate(run)
                if gate == "go":
                    self._start(run)
                elif gate == "never":
                    run.state = "skipped"
                    self._out(f"[launcher] {run.name} skipped: a dependency can never be met")
            elif run.state in ("running", "ready"):
                verdict = self._watch(run, now)
                if verdict is not None:
                    return verdict
        if all(r.state in ("completed", "failed", "skipped") for r in self.runs.values()):
            return 1 if any(r.state == "failed" for r in self.runs.values()) else 0
        return None

    def _gate(self, run: _Run) -> str:
        """'go' when every dependency's condition holds, 'never' if one cannot, else 'wait'."""
        for dep_name, dep in run.spec.depends_on.items():
            other = self.runs.get(dep_name)
            if other is None:  # excluded here: it runs elsewhere (another machine, a swap)
                continue
            final = other.state in ("completed", "failed", "skipped")
            ok = {
                "process_started": other.state != "pending",
                "process_healthy": other.state == "ready",
                "process_log_ready": other.state == "ready",
                "process_completed": other.state in ("completed", "failed"),
                "process_completed_successfully": other.state == "completed",
            }[dep.condition]
            if not ok:
                return "never" if final else "wait"
        return "go"

    def _start(self, run: _Run) -> None:
        env = dict(self.env, **variables(run.spec.environment))
        run.popen = subprocess.Popen(
            ["bash", "-c", run.spec.command],
            cwd=run.spec.working_dir or None,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            start_new_session=True,
            preexec_fn=_die_with_launcher,
        )
        run.state = "running" if run.spec.readiness_probe else "ready"
        probe = run.spec.readiness_probe
        run.next_probe_s = time.monotonic() + (probe.initial_delay_seconds if probe else 0)
        run.reader = threading.Thread(target=self._relay, args=(run, run.popen), daemon=True)
        run.reader.start()
        self._out(f"[launcher] started {run.name} (pid {run.popen.pid})")

    def _relay(self, run: _Run, popen: subprocess.Popen[bytes]) -> None:
        assert popen.stdout is not None
        for raw in popen.stdout:
            self._out(f"{run.name:>12} | {raw.decode(errors='replace').rstrip()}")

    def _watch(self, run: _Run, now: float) -> int | None:
        assert run.popen is not None
        code = run.popen.poll()
        if code is None:
            probe = run.spec.readiness_probe
            if run.state == "running" and probe and probe.exec and now >= run.next_probe_s:
                run.next_probe_s = now + probe.period_seconds
                why = self._probe(probe.exec.command, probe.timeout_seconds)
                if why is None:
                    run.state, run.probe_failures = "ready", 0
                    self._out(f"[launcher] {run.name} is ready")
                else:
                    run.probe_failures += 1
                    if run.probe_failures >= probe.failure_threshold:
                        self._out(
                            f"[launcher] {run.name} is not ready: its probe failed "
                            f"{run.probe_failures} times in a row ({probe.exec.command}: "
                            f"{why}); stopping it"
                        )
                        self._stop_group(run)
            return None
        if run.reader:
            run.reader.join(timeout=1.0)
        run.exit_code = code
        run.state = "completed" if code == 0 else "failed"
        self._out(f"[launcher] {run.name} exited with {code}")
        policy = run.spec.availability
        if policy.exit_on_end:
            return code
        if policy.restart == "exit_on_failure" and code != 0:
            return code
        wants = policy.restart == "always" or (policy.restart == "on_failure" and code != 0)
        if wants and (policy.max_restarts == 0 or run.restarts < policy.max_restarts):
            run.restarts += 1
            run.state, run.probe_failures = "pending", 0
            run.next_start_s = now + policy.backoff_seconds
            self._out(f"[launcher] restarting {run.name} in {policy.backoff_seconds} s")
        elif wants:
            self._out(
                f"[launcher] {run.name} gave up after {run.restarts} restarts "
                f"(max_restarts {policy.max_restarts}); stopping the graph"
            )
            return code or 1
        return None

    def _probe(self, command: str, timeout_s: int) -> str | None:
        """None when the probe passes; else its last line of output, or why it gave none."""
        try:
            done = subprocess.run(
                ["bash", "-c", command],
                env=self.env,
                capture_output=True,
                timeout=timeout_s,
                check=False,
            )
        except subprocess.TimeoutExpired:
            return f"no answer in {timeout_s} s"
        if done.returncode == 0:
            return None
        said = (done.stderr + done.stdout).decode(errors="replace").strip().splitlines()
        return said[-1] if said else f"exit {done.returncode}"

    def _stop_group(self, run: _Run) -> None:
        """Stop one live process group: its signal, then SIGKILL on timeout."""
        assert run.popen is not None
        _signal_group(run.popen, run.spec.shutdown.signal)
        try:
            run.popen.wait(timeout=run.spec.shutdown.timeout_seconds)
        except subprocess.TimeoutExpired:
            _signal_group(run.popen, signal.SIGKILL)
            run.popen.wait()

    def shutdown(self) -> None:
        """Stop every live process group, newest first: its signal, then SIGKILL on timeout."""
        live = [r for r in reversed(self.runs.values()) if r.popen and r.popen.poll() is None]
        for run in live:
            _signal_group(run.popen, run.spec.shutdown.signal)  # type: ignore[arg-type]
        for run in live:
            assert run.popen is not None
            try:
                run.popen.wait(timeout=run.spec.shutdown.timeout_seconds)
            except subprocess.TimeoutExpired:
                _signal_group(run.popen, signal.SIGKILL)
                run.popen.wait()
            self._out(f"[launcher] stopped {run.name}")
        for run in self.runs.values():
            if run.popen:  # children a process left behind in its group
                _signal_group(run.popen, signal.SIGKILL)


def _die_with_launcher() -> None:
    """In the child: get SIGTERM if the launcher dies, even by SIGKILL (Linux), so no orphan."""
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


def _signal_group(popen: subprocess.Popen[bytes], sig: int) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.killpg(popen.pid, sig)


def _print(line: str) -> None:
    sys.stdout.write(line + "\n")
    sys.stdout.flush()
