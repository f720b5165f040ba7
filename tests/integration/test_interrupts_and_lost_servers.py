"""A Ctrl-C of train and evaluate (one line, the exit code of an interrupt, no traceback), given
servers that go away (reconnected once, else dropped; the run stops when none is left), and the
messages that name a cause (a closed connection, a taken port, a real-time stub, a gait set).
On the trainer's stubs; the same against real servers is in test_rcssserver3d.py."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest
from interrupts import TFSWALK, interrupt_when

from agent.gait.gait_file import gait_to_dict, load_gait
from agent.protocol.framing import ConnectionClosed
from server_stub.launcher import StubProcess, find_free_port
from trainer.engines.session import CLOSED_BY_GIVEN_SERVER, TrialSession
from trainer.trials.trial_spec import PAPER_TRIAL
from trainer.workers.pool import WorkerPool
from trainer.workers.worker import EvalTask, ServerAddress, WorkerSpec

ROOT = Path(__file__).resolve().parents[2]
STARTER = load_gait(ROOT / "gaits" / "starter.yaml")
#: what Python's default logging format looks like ("WARNING:trainer.engines.session:...")
DEFAULT_LOG_FORMAT = re.compile(r"^(DEBUG|INFO|WARNING|ERROR):[\w.]+:")


def _lines(path: Path) -> int:
    try:
        return path.read_text().count("\n")
    except OSError:
        return 0


def test_ctrl_c_of_train_is_one_line_with_the_command_to_continue(tmp_path: Path) -> None:
    run = tmp_path / "my run"
    args = ["train", "--out", str(run), "--restarts", "1", "--population", "10", "--generations", "3",
            "--trial-duration", "5", "--workers", "2", "--final-repeats", "2", "--final-candidates", "2"]
    res = interrupt_when(args, lambda: _lines(run / "evaluations.jsonl") >= 12, tmp_path)
    assert res.returncode == 130
    assert "Traceback" not in res.stderr and "KeyboardInterrupt" not in res.stderr
    last = [line for line in res.stderr.replace("\r", "\n").splitlines() if line.strip()][-1]
    assert last == f"interrupted: continue with  tfswalk train --resume '{run}'"
    again = subprocess.run(TFSWALK + ["train", "--resume", str(run)], capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    assert "trials walked on: own stubs (inprocess, 2 workers)" in again.stdout


def test_ctrl_c_of_evaluate_prints_the_mean_of_the_trials_it_finished(tmp_path: Path) -> None:
    args = ["evaluate", str(ROOT / "gaits" / "starter.yaml"), "--repeats", "50", "--trial-duration", "3"]
    res = interrupt_when(args, lambda: "trial 1:" in (tmp_path / "stdout.txt").read_text(), tmp_path)
    assert res.returncode == 130
    assert "Traceback" not in res.stderr and "Aborted!" not in res.stderr + res.stdout
    done = len(re.findall(r"^trial \d+:", res.stdout, flags=re.MULTILINE))
    assert done >= 2 and f"mean over {done} of 50 (robot type 0): speed" in res.stdout
    assert res.stderr.strip().splitlines()[-1] == f"interrupted after {done} of 50 trials"  # after the progress bar


# ------------------------------------------------------------------------ given servers that go away


def _given_spec(stub: StubProcess) -> WorkerSpec:
    return WorkerSpec(trial=PAPER_TRIAL.with_duration(1.0), gait_template=gait_to_dict(STARTER),
                      server=ServerAddress(stub.host, stub.agent_port, stub.monitor_port))


def _tasks(n: int) -> list[EvalTask]:
    return [EvalTask(i, 0, i, 0, tuple(STARTER.genes), (0.0, 0.0, 0.1 * i)) for i in range(n)]


def test_a_given_server_that_comes_back_is_reconnected_and_the_trial_repeated(
        capfd: pytest.CaptureFixture[str]) -> None:
    stub = StubProcess.start(extra_args=("--no-vision",))
    ports = (stub.agent_port, stub.monitor_port)
    try:
        with WorkerPool([_given_spec(stub)]) as pool:
            first = [payload for _, payload in pool.evaluate(_tasks(1))]
            stub.stop()  # the server goes down between two trials and comes back on its ports
            stub = StubProcess.start(*ports, extra_args=("--no-vision",))
            second = [payload for _, payload in pool.evaluate(_tasks(1))]
    finally:
        stub.stop()
    assert first[0].error is None and second[0].error is None and second[0].attempts == 2
    err = capfd.readouterr().err
    warnings = [line for line in err.splitlines() if "trial 0 failed" in line]
    assert len(warnings) == 1
    assert warnings[0].startswith("WARNING trainer.workers.worker: ")  # the one log format, in the workers too
    assert CLOSED_BY_GIVEN_SERVER in warnings[0] and "reconnected to" in warnings[0]
    assert not any(DEFAULT_LOG_FORMAT.match(line) for line in err.splitlines())


def test_a_given_server_that_is_gone_is_dropped_and_the_others_walk_its_trials(
        caplog: pytest.LogCaptureFixture) -> None:
    a, b = StubProcess.start(extra_args=("--no-vision",)), StubProcess.start(extra_args=("--no-vision",))
    results = {}
    try:
        with WorkerPool([_given_spec(a), _given_spec(b)]) as pool:
            for n, (task, payload) in enumerate(pool.evaluate(_tasks(6))):
                results[task.task_id] = payload
                if n == 0:
                    a.stop()
            lost = list(pool.lost)
    finally:
        a.stop()
        b.stop()
    assert sorted(results) == list(range(6)) and all(r.error is None for r in results.values())
    assert len(lost) == 1 and f"server {a.host}:{a.agent_port}:{a.monitor_port} dropped" in lost[0]
    dropped = [r for r in caplog.records if "dropped" in r.getMessage()]
    assert len(dropped) == 1 and dropped[0].levelname == "WARNING"
    assert "going on with the other 1 server" in dropped[0].getMessage()


def test_the_run_stops_with_a_clear_message_when_no_given_server_is_left(tmp_path: Path) -> None:
    dead = f"127.0.0.1:{find_free_port()}:{find_free_port()}"  # nothing listens there
    res = subprocess.run(TFSWALK + ["train", "--server", dead, "--population", "4", "--generations", "1",
                                    "--trial-duration", "1", "--out", str(tmp_path / "r")],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 1 and "Traceback" not in res.stderr
    assert "no server left:" in res.stderr and f"server {dead} dropped after a failed reconnect" in res.stderr
    assert f"continue with  tfswalk train --resume {tmp_path / 'r'}" in res.stderr


def test_a_given_server_that_closed_the_connection_is_asked_whether_it_crashed() -> None:
    spec = WorkerSpec(trial=PAPER_TRIAL, gait_template=gait_to_dict(STARTER),
                      server=ServerAddress("127.0.0.1", 3100, 3200))
    session = TrialSession(spec)
    assert session.failure_cause(ConnectionClosed("connection closed by the peer")) == (
        "the server closed the connection: did it crash (see its log) or is it not in sync mode?")
    assert session.failure_cause(TimeoutError("no perception for 10 s")) == "no perception for 10 s"


# ------------------------------------------------------------------------ messages


def test_evaluate_against_a_given_server_that_crashed_says_what_that_may_mean(tmp_path: Path) -> None:
    """A server that accepts the agent and the monitor and then closes both (as a crashed one does)."""
    import socket
    import threading

    listeners = [socket.create_server(("127.0.0.1", 0)) for _ in range(2)]

    def accept_and_close(sock: socket.socket) -> None:
        for _ in range(2):
            try:
                conn, _ = sock.accept()
            except OSError:
                return
            conn.close()

    threads = [threading.Thread(target=accept_and_close, args=(s,), daemon=True) for s in listeners]
    for t in threads:
        t.start()
    address = f"127.0.0.1:{listeners[0].getsockname()[1]}:{listeners[1].getsockname()[1]}"
    try:
        res = subprocess.run(TFSWALK + ["evaluate", str(ROOT / "gaits" / "starter.yaml"), "--server", address],
                             capture_output=True, text=True, timeout=60)
    finally:
        for s in listeners:
            s.close()
    assert res.returncode == 1 and "Traceback" not in res.stderr
    assert res.stderr.strip() == ("Error: trial 0 failed: the server closed the connection: did it crash (see its "
                                  "log) or is it not in sync mode?")


def test_the_stub_names_the_port_that_is_taken() -> None:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        taken = s.getsockname()[1]
        agent_port = find_free_port()
        proc = subprocess.run([sys.executable, "-m", "server_stub", "--agent-port", str(agent_port),
                               "--monitor-port", str(taken)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    line = next(line for line in proc.stderr.splitlines() if "tfswalk stub:" in line)
    assert f"the monitor port {taken} on 127.0.0.1 is taken" in line and str(agent_port) not in line
    assert "--monitor-port" in line


def test_a_real_time_stub_is_refused_with_what_to_do_for_a_stub() -> None:
    stub = StubProcess.start(extra_args=("--realtime", "--no-vision"))
    try:
        res = subprocess.run(TFSWALK + ["evaluate", str(ROOT / "gaits" / "starter.yaml"), "--server",
                                        f"127.0.0.1:{stub.agent_port}:{stub.monitor_port}"],
                             capture_output=True, text=True, timeout=120)
    finally:
        stub.stop()
    assert res.returncode == 1 and "Traceback" not in res.stderr
    assert "real-time mode looks ON" in res.stderr and "A tfswalk stub: start it without --realtime" in res.stderr


def test_evaluate_given_a_gait_set_points_to_compare() -> None:
    res = subprocess.run(TFSWALK + ["evaluate", str(ROOT / "gaits" / "sets" / "random40.yaml")],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 1 and "Traceback" not in res.stderr
    assert "a gait set (40 gaits), not one gait: walk a set with tfswalk compare" in res.stderr
    assert "unknown key" not in res.stderr


def test_train_and_its_workers_log_in_one_format(tmp_path: Path) -> None:
    """A worker's warning (a given server that went away and came back) in the format of the main process."""
    stub = StubProcess.start(extra_args=("--no-vision",))
    ports = (stub.agent_port, stub.monitor_port)
    out = tmp_path / "r"
    proc = subprocess.Popen(TFSWALK + ["train", "--server", f"127.0.0.1:{ports[0]}:{ports[1]}", "--population", "4",
                                       "--generations", "2", "--trial-duration", "1", "--final-repeats", "1",
                                       "--final-candidates", "1", "--out", str(out), "--log-level", "INFO"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while _lines(out / "evaluations.jsonl") < 2 and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
        stub.stop()
        stub = StubProcess.start(*ports, extra_args=("--no-vision",))
        _, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
        stub.stop()
    assert proc.returncode == 0, err
    logged = [line for line in err.replace("\r", "\n").splitlines() if re.match(r"^(INFO|WARNING) ", line)]
    assert any(line.startswith("WARNING trainer.workers.worker: trial ") for line in logged)
    assert not any(DEFAULT_LOG_FORMAT.match(line) for line in err.splitlines())
    rows = [json.loads(line) for line in (out / "evaluations.jsonl").read_text().splitlines()]
    assert all(r["end_reason"] != "error" for r in rows)
