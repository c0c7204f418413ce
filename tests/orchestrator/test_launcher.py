"""The built-in launcher: order, readiness, restarts, swaps, exit codes, no orphans."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest
import yaml

from orchestrator import compose
from orchestrator.launcher import Launcher

ROOT = Path(__file__).resolve().parents[2]


def _project(tmp_path: Path, text: str) -> compose.Project:
    path = tmp_path / "pc.yaml"
    path.write_text(textwrap.dedent(text))
    return compose.load(path)


def _run(launcher: Launcher) -> tuple[int, list[str]]:
    lines: list[str] = []
    launcher._out = lines.append
    return launcher.run(), lines


def test_dependency_order_and_readiness_gate(tmp_path: Path) -> None:
    log = tmp_path / "order.log"
    project = _project(
        tmp_path,
        f"""
        processes:
          last:
            command: echo last >> {log}
            depends_on:
              middle: {{condition: process_completed_successfully}}
            availability: {{exit_on_end: true}}
          middle:
            command: echo middle >> {log}
            depends_on:
              first: {{condition: process_healthy}}
          first:
            command: echo hello; sleep 0.3; touch {tmp_path}/ready; echo first >> {log}; sleep 30
            readiness_probe:
              exec: {{command: test -f {tmp_path}/ready}}
              period_seconds: 1
        """,
    )
    code, lines = _run(Launcher(project))
    assert code == 0
    assert log.read_text().split() == ["first", "middle", "last"]
    assert any("first is ready" in line for line in lines)
    assert "       first | hello" in lines


def test_restart_on_failure_then_give_up_and_report_failure(tmp_path: Path) -> None:
    counter = tmp_path / "count"
    project = _project(
        tmp_path,
        f"""
        processes:
          crashy:
            command: echo x >> {counter}; exit 3
            availability: {{restart: on_failure, backoff_seconds: 0, max_restarts: 2}}
        """,
    )
    code, lines = _run(Launcher(project))
    assert code == 3  # the graph stops with the exit code of the process that gave up
    assert counter.read_text().count("x") == 3
    assert sum("restarting crashy" in line for line in lines) == 2
    assert any("crashy gave up after 2 restarts" in line for line in lines)


def test_a_process_whose_probe_keeps_failing_is_stopped_as_failed(tmp_path: Path) -> None:
    """The probe's failure_threshold: three failed probes in a row stop the process, and the
    launcher says what the probe said last."""
    project = _project(
        tmp_path,
        """
        processes:
          stuck:
            command: sleep 30
            readiness_probe:
              exec: {command: "echo 0 probes arrived >&2; exit 1"}
              period_seconds: 1
              failure_threshold: 3
          after:
            command: echo never
            depends_on: {stuck: {condition: process_healthy}}
        """,
    )
    code, lines = _run(Launcher(project))
    assert code == 1
    assert any("stuck is not ready: its probe failed 3 times in a row" in line for line in lines)
    assert any(line.endswith(": 0 probes arrived); stopping it") for line in lines)
    assert not any("never" in line and "after |" in line for line in lines)


def test_exit_on_failure_stops_everything_with_its_code(tmp_path: Path) -> None:
    project = _project(
        tmp_path,
        """
        processes:
          server: {command: sleep 30}
          job:
            command: sleep 0.2; exit 7
            availability: {restart: exit_on_failure}
        """,
    )
    started = time.monotonic()
    code, _ = _run(Launcher(project))
    assert code == 7 and time.monotonic() - started < 20


def test_swap_only_and_except(tmp_path: Path) -> None:
    out = tmp_path / "out"
    text = f"""
        processes:
          a: {{command: echo a >> {out}}}
          b:
            command: echo b >> {out}
            depends_on: {{a: {{condition: process_completed}}}}
          c: {{command: echo c >> {out}}}
        """
    code, _ = _run(Launcher(_project(tmp_path, text), swaps={"b": f"echo swapped >> {out}"}))
    assert code == 0 and sorted(out.read_text().split()) == ["a", "c", "swapped"]
    out.unlink()
    _run(Launcher(_project(tmp_path, text), only=["b"]))
    assert out.read_text().split() == ["a", "b"]
    out.unlink()
    _run(Launcher(_project(tmp_path, text), only=["b"], exclude=["a"]))
    assert out.read_text().split() == ["b"]
    with pytest.raises(ValueError, match="no such process"):
        Launcher(_project(tmp_path, text), only=["zzz"])


def test_cycles_and_unknown_dependencies_are_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="cycle"):
        Launcher(
            _project(
                tmp_path,
                """
                processes:
                  a: {command: "true", depends_on: {b: {}}}
                  b: {command: "true", depends_on: {a: {}}}
                """,
            )
        )
    with pytest.raises(ValueError, match="unknown process"):
        _project(tmp_path, "processes:\n  a: {command: 'true', depends_on: {nope: {}}}\n")


def _alive(pid: int) -> bool:
    """True for a running process; a killed zombie waiting for init to reap it is not."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except FileNotFoundError:
        return False
    return "\nState:\tZ" not in status


def test_ctrl_c_stops_every_process_group_with_no_orphan(tmp_path: Path) -> None:
    pids = tmp_path / "pids"
    compose_file = tmp_path / "pc.yaml"
    compose_file.write_text(
        yaml.safe_dump(
            {
                "processes": {
                    # a child that ignores SIGTERM and a grandchild in the background
                    "stubborn": {
                        "command": f"trap '' TERM; sleep 60 & echo $! >> {pids}; "
                        f"echo $$ >> {pids}; wait",
                        "shutdown": {"timeout_seconds": 1},
                    },
                    "plain": {"command": f"echo $$ >> {pids}; exec sleep 60"},
                }
            }
        )
    )
    launcher = subprocess.Popen(
        [sys.executable, "-m", "orchestrator.cli", "up", "-f", str(compose_file)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and (not pids.exists() or len(pids.read_text().split()) < 3):
        time.sleep(0.1)
    recorded = [int(p) for p in pids.read_text().split()]
    assert len(recorded) == 3 and all(_alive(p) for p in recorded)
    launcher.send_signal(signal.SIGINT)
    assert launcher.wait(timeout=20) == 0
    time.sleep(0.2)
    assert not [p for p in recorded if _alive(p)]


def test_stop_from_another_thread(tmp_path: Path) -> None:
    launcher = Launcher(_project(tmp_path, "processes:\n  s: {command: sleep 30}\n"))
    threading.Timer(0.5, launcher.stop).start()
    code, lines = _run(launcher)
    assert code == 0 and any("stopped s" in line for line in lines)


def test_children_die_with_a_killed_launcher(tmp_path: Path) -> None:
    pids = tmp_path / "pids"
    compose_file = tmp_path / "pc.yaml"
    compose_file.write_text(
        yaml.safe_dump({"processes": {"s": {"command": f"echo $$ >> {pids}; exec sleep 60"}}})
    )
    launcher = subprocess.Popen(
        [sys.executable, "-m", "orchestrator.cli", "up", "-f", str(compose_file)],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        start_new_session=True,
    )
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and not pids.exists():
        time.sleep(0.1)
    child = int(pids.read_text().split()[0])
    launcher.kill()  # SIGKILL: no chance to clean up
    launcher.wait()
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and _alive(child):
        time.sleep(0.1)
    assert not _alive(child)
