"""The real-rcssserver3d launcher: generated scripts (pure), install discovery, and, where an
rcssserver3d is installed (``$RCSSSERVER3D`` or PATH; CI has none), the real server's quirks."""

from __future__ import annotations

import os
import signal
import socket
import time
from pathlib import Path

import pytest
from stub_client import printed_clock_after

from trainer.engines.rcssserver3d import (
    TRIAL_RULES,
    Rcssserver3dError,
    Rcssserver3dInstall,
    RealServer,
    find_rcssserver3d,
    process_listens_on,
    server_script_text,
    spark_script_text,
)

STOCK_SPARK = ("$serverType = 'tcp'\n$threadedAgentControl = true\n$serverMultiThreadedMode = true\n"
               "$agentSyncMode = false\n")
STOCK_SERVER = ("$enableRealTimeMode = true\n$enableInternalMonitor = false\n"
                "sparkSetupServer()\nsparkSetupInput()\nrun \"naosoccersim.rb\"\n")


def test_spark_copy_turns_both_threading_switches_off() -> None:
    out = spark_script_text(STOCK_SPARK)
    assert "$threadedAgentControl = false" in out and "$serverMultiThreadedMode = false" in out
    assert "$threadedAgentControl = true" not in out and "$agentSyncMode = false" in out


def test_sync_mode_is_set_right_before_the_server_setup_and_real_time_is_off() -> None:
    out = server_script_text(STOCK_SERVER, "sync", "standard")
    lines = out.splitlines()
    assert lines[lines.index("sparkSetupServer()") - 1] == "$agentSyncMode = true"
    assert "$enableRealTimeMode = false" in lines and "$enableRealTimeMode = true" not in lines
    assert "addSoccerVar" not in out


def test_realtime_mode_and_trial_rules_after_the_soccer_setup() -> None:
    out = server_script_text(STOCK_SERVER, "realtime", "trial")
    assert "$agentSyncMode = false" in out and "$enableRealTimeMode = true" in out
    rules = [ln for ln in out.splitlines() if ln.startswith("addSoccerVar")]
    assert len(rules) == len(TRIAL_RULES)
    assert out.index("naosoccersim.rb") < out.index("addSoccerVar('BeamNoiseXY', 0.0)")


def test_a_script_without_the_server_setup_call_is_refused() -> None:
    with pytest.raises(ValueError, match="sparkSetupServer"):
        server_script_text("$enableRealTimeMode = true\n")
    with pytest.raises(ValueError, match="mode"):
        server_script_text(STOCK_SERVER, "fast")  # type: ignore[arg-type]


def _fake_install(root: Path) -> Path:
    exe = root / "bin" / "rcssserver3d"
    exe.parent.mkdir(parents=True)
    exe.write_text("#!/bin/sh\nexit 0\n")
    exe.chmod(0o755)
    (root / "share" / "simspark").mkdir(parents=True)
    (root / "share" / "simspark" / "spark.rb").write_text(STOCK_SPARK)
    (root / "share" / "rcssserver3d").mkdir(parents=True)
    (root / "share" / "rcssserver3d" / "rcssserver3d.rb").write_text(STOCK_SERVER)
    (root / "lib" / "simspark").mkdir(parents=True)
    return exe


def test_install_is_found_from_the_executable_path(tmp_path: Path) -> None:
    exe = _fake_install(tmp_path)
    inst = Rcssserver3dInstall.from_executable(exe)
    assert inst.spark_rb.name == "spark.rb" and inst.server_rb.name == "rcssserver3d.rb"
    assert inst.library_dirs == ((tmp_path / "lib" / "simspark").resolve(),)


def test_a_kept_stock_copy_of_spark_rb_wins(tmp_path: Path) -> None:
    exe = _fake_install(tmp_path)
    (tmp_path / "share" / "simspark" / "spark.rb.orig").write_text(STOCK_SPARK)
    assert Rcssserver3dInstall.from_executable(exe).spark_rb.name == "spark.rb.orig"


def test_env_var_then_path_and_a_clear_error_without_either(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    exe = _fake_install(tmp_path)
    monkeypatch.setenv("RCSSSERVER3D", str(exe))
    assert find_rcssserver3d().executable == exe.resolve()
    monkeypatch.delenv("RCSSSERVER3D")
    monkeypatch.setenv("PATH", str(tmp_path / "nothing-here"))
    with pytest.raises(Rcssserver3dError, match="--rcssserver3d PATH"):
        find_rcssserver3d()
    with pytest.raises(Rcssserver3dError, match="missing"):
        (tmp_path / "share" / "rcssserver3d" / "rcssserver3d.rb").unlink()
        Rcssserver3dInstall.from_executable(exe)


# ----------------------------------------------------------------------------- against a real server
def _real_install() -> Rcssserver3dInstall | None:
    try:
        inst = find_rcssserver3d()
    except Rcssserver3dError:
        return None
    return inst if (inst.server_rb.parent / "naosoccersim.rb").exists() else None


REAL = _real_install()
needs_real = pytest.mark.skipif(REAL is None, reason="no rcssserver3d installed ($RCSSSERVER3D or PATH)")


@needs_real
def test_real_server_listens_on_its_own_ports_and_stops_by_sigint_though_it_ignores_sigterm() -> None:
    server = RealServer.start(REAL)
    try:
        assert process_listens_on(server.pid, server.agent_port, server.monitor_port)
        os.kill(server.pid, signal.SIGTERM)
        time.sleep(0.5)
        assert server.alive(), "rcssserver3d 0.7.3 ignores SIGTERM"
    finally:
        server.stop()
    assert not server.alive() and not server.run_dir.exists()


@needs_real
def test_real_server_refuses_a_taken_port_instead_of_silently_moving() -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        taken = s.getsockname()[1]
        with pytest.raises(Rcssserver3dError, match="in use"):
            RealServer.start(REAL, agent_port=taken, monitor_port=taken + 1 if taken < 65535 else taken - 1)


@needs_real
def test_trial_on_a_real_server_that_free_ran_and_got_unknown_commands() -> None:
    """Sync mode free-runs until an agent joins (a monitor backlog of old frames), and unknown trainer
    commands are ignored: a trial after both is judged from its own start."""
    from agent.gait.gait_file import gait_to_dict, load_gait
    from trainer.engines.monitor_client import MonitorClient
    from trainer.engines.session import TrialSession
    from trainer.runs.config import DEFAULT_TEMPLATE
    from trainer.trials.trial_spec import PAPER_TRIAL
    from trainer.workers.worker import ServerAddress, WorkerSpec

    with RealServer.start(REAL) as server:
        early = MonitorClient(server.host, server.monitor_port, timeout_s=5.0)
        early.send_commands(["(tfswalkNoSuchCommand 1 2 3)"])
        time.sleep(1.0)  # let it free-run: one core at 100 %, sim time far on
        early.close()
        gait = load_gait(DEFAULT_TEMPLATE)
        spec = WorkerSpec(trial=PAPER_TRIAL.with_duration(3.0), gait_template=gait_to_dict(gait),
                          server=ServerAddress.parse(server.address))
        session = TrialSession(spec)
        try:
            session._send("(tfswalkStandReset x)")  # a stub-only extension: ignored
            res = session.evaluate(gait.genes)
        finally:
            session.close()
        assert server.alive()
    assert not res.fell and 2.9 <= res.sim_time_s <= 3.1 and 0.5 < res.distance_m < 3.0


@needs_real
def test_robots_whose_own_stand_pose_topples_them_are_placed_and_their_trials_judged() -> None:
    """The real monitor stream comes in bursts: a robot that stands in a deep crouch (the gait's own
    pose) and topples within the burst that showed it placed must count as placed, its trial a fall."""
    from trainer.engines.session import TrialSession
    from trainer.instruments.controllers import controller_template
    from trainer.trials.trial_spec import PAPER_TRIAL
    from trainer.workers.worker import ServerAddress, WorkerSpec

    genes = (30.0, -50.0, 10.0, -10.0, -20.0, 0.6)  # stands at hip 30, knee -50 deg: it sits down
    with RealServer.start(REAL) as server:
        spec = WorkerSpec(trial=PAPER_TRIAL.with_duration(3.0), gait_template=controller_template("own-pose"),
                          server=ServerAddress.parse(server.address))
        session = TrialSession(spec)
        try:
            results = [session.evaluate(genes, (0.001 * k, 0.0, 0.0)) for k in range(2)]
        finally:
            session.close()
    assert all(r.sim_time_s <= 3.1 for r in results)


@needs_real
def test_a_robot_placed_by_the_trainer_hangs_until_a_joint_moves() -> None:
    from trainer.instruments.probes import run_probes

    with RealServer.start(REAL) as server:
        r = run_probes(server.host, server.agent_port, server.monitor_port, ("move_hang",))["move_hang"]
    assert r["z_after_move_m"] == pytest.approx(0.4, abs=0.01) and r["up_z_after_move"] > 0.99
    assert r["z_after_joint_moves_m"] < 0.2


def test_real_server_options_refuse_an_address_too() -> None:
    from click.testing import CliRunner

    from agent.cli import main

    gait = str(Path(__file__).resolve().parents[2] / "gaits" / "starter.yaml")
    res = CliRunner().invoke(main, ["evaluate", gait, "--real-server", "--server", "127.0.0.1:3100:3200"])
    assert res.exit_code == 2 and "cannot go with --server" in res.output and "Traceback" not in res.output
    res = CliRunner().invoke(main, ["train", "--real-servers", "2", "--server", "127.0.0.1:3100:3200"])
    assert res.exit_code == 2 and "cannot go with --server" in res.output


def test_no_rcssserver3d_is_one_line(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    from click.testing import CliRunner

    from agent.cli import main

    monkeypatch.delenv("RCSSSERVER3D", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))
    gait = str(Path(__file__).resolve().parents[2] / "gaits" / "starter.yaml")
    res = CliRunner().invoke(main, ["evaluate", gait, "--real-server", "--trial-duration", "1"])
    assert res.exit_code == 1 and "no rcssserver3d found" in res.output and "Traceback" not in res.output


@needs_real
def test_evaluate_and_train_start_their_own_real_servers(tmp_path: Path) -> None:
    from click.testing import CliRunner

    from agent.cli import main

    gait = str(Path(__file__).resolve().parents[2] / "gaits" / "starter.yaml")
    res = CliRunner().invoke(main, ["evaluate", gait, "--real-server", "--trial-duration", "2", "--json"])
    assert res.exit_code == 0, res.output
    assert '"fell": false' in res.output
    res = CliRunner().invoke(main, ["train", "--real-servers", "2", "--population", "4", "--generations", "1",
                                    "--trial-duration", "1", "--final-repeats", "1", "--out", str(tmp_path / "run")])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "run" / "best.yaml").exists()


@needs_real
def test_the_real_server_prints_the_32_bit_clock_the_stub_prints() -> None:
    """rcssserver3d's clock is a 32-bit float: around 101.39 s the printed steps go uneven, just as
    server_stub.rules.clock prints them (the reason the walk counts cycles: agent.behaviours.walk)."""
    from server_stub.rules.clock import ServerClock

    with RealServer.start(REAL) as server:
        seen = [t for t in printed_clock_after(server.host, server.agent_port, 101.6) if t >= 100.0]
    clock, expected = ServerClock(), []
    while round(clock.now_s, 2) < seen[-1]:
        clock.advance()
        if round(clock.now_s, 2) >= seen[0]:
            expected.append(round(clock.now_s, 2))
    assert seen == expected
    assert 0.01 in {round(b - a, 2) for a, b in zip(seen, seen[1:], strict=False)}


@needs_real
def test_a_joint_pushed_into_its_stop_comes_back_on_the_real_server_as_on_the_stub() -> None:
    """The 0.7.3 stop rule ignores a command while the joint is at or past its stop, yet ODE's hard
    stop (bounce 1) keeps putting it back inside: the arm comes back at once (tests/trainer/test_probes.py
    checks the stub against the same figure)."""
    from trainer.instruments.probes import run_probes

    with RealServer.start(REAL) as server:
        r = run_probes(server.host, server.agent_port, server.monitor_port, ("stop_release",))["stop_release"]
    assert r["laj2_change_deg"] == pytest.approx(25.8, abs=3.0)


@needs_real
def test_a_rolled_and_a_dropped_ball_on_the_real_server_as_the_stub_is_checked_against() -> None:
    """SimSpark's ball drag stops a ball rolled at 1 m/s after 0.68 m and its bouncy contact sends a
    ball dropped from 1 m back up 0.345 m (tests/trainer/test_probes.py checks the stub against them)."""
    from trainer.instruments.probes import run_probes

    with RealServer.start(REAL) as server:
        r = run_probes(server.host, server.agent_port, server.monitor_port, ("ball_roll", "ball_bounce"))
    assert r["ball_roll"]["v1_rest_m"] == pytest.approx(0.68, abs=0.05)
    assert r["ball_roll"]["v3_rest_m"] == pytest.approx(2.03, abs=0.1)
    assert r["ball_bounce"]["first_rebound_top_m"] == pytest.approx(0.345, abs=0.05)


@needs_real
def test_a_quick_shuffle_lets_each_foot_go_on_the_real_server_as_on_the_stub() -> None:
    """ODE's stiff contacts let a lifting foot go at once: in the quick shuffle both feet touch in
    8-11 % of the cycles and a foot's contact lasts about 3.5 cycles (tests/trainer/test_probes.py checks
    the stub against the same figures)."""
    from trainer.instruments.probes import run_probes

    with RealServer.start(REAL) as server:
        r = run_probes(server.host, server.agent_port, server.monitor_port,
                       ("step_contact_quick",))["step_contact_quick"]
    assert r["fell"] == 0.0
    assert 0.05 <= r["both_feet_frac"] <= 0.15
    assert r["contact_run_cycles"] == pytest.approx(3.5, abs=0.2)


@needs_real
def test_a_real_trial_starts_from_a_robot_standing_on_the_ground_not_hanging_where_it_was_placed() -> None:
    """The move leaves the robot at z 0.4 until a hinge moves; the settle's nudge wakes it, so the walk
    starts standing (torso about 0.375 m), as on the stub, and not with a 2.5 cm drop."""
    from agent.gait.gait_file import gait_to_dict, load_gait
    from trainer.engines.session import TrialSession
    from trainer.runs.config import DEFAULT_TEMPLATE
    from trainer.trials.trial_spec import PAPER_TRIAL
    from trainer.workers.worker import ServerAddress, WorkerSpec

    with RealServer.start(REAL) as server:
        gait = load_gait(DEFAULT_TEMPLATE)
        session = TrialSession(WorkerSpec(trial=PAPER_TRIAL.with_duration(1.0), gait_template=gait_to_dict(gait),
                                          server=ServerAddress.parse(server.address)))
        try:
            heights = []
            for _ in range(2):  # the first trial on a new server, and one after a walk
                session.evaluate(gait.genes)
                heights.append(session.settled_z_m)
        finally:
            session.close()
    assert all(z is not None and 0.36 < z < 0.385 for z in heights), heights


# ----------------------------------------------------------------------------- servers that die, resumes, Ctrl-C
def _server_pids(run_dirs: Path) -> dict[Path, int]:
    """The rcssserver3d processes running in the run directories under ``run_dirs`` (by their cwd)."""
    dirs = {d.resolve() for d in run_dirs.iterdir()} if run_dirs.is_dir() else set()
    found: dict[Path, int] = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cwd = Path(os.readlink(entry / "cwd"))
        except OSError:
            continue
        if cwd in dirs:
            found[cwd] = int(entry.name)
    return found


def _logged(run: Path) -> list[dict]:
    import json

    path = run / "evaluations.jsonl"
    return [json.loads(line) for line in path.read_text().splitlines()] if path.exists() else []


@needs_real
def test_an_own_real_server_that_dies_is_reaped_and_replaced_and_the_trial_walked_there(tmp_path: Path) -> None:
    from agent.gait.gait_file import gait_to_dict, load_gait
    from trainer.engines.session import TrialSession
    from trainer.runs.config import DEFAULT_TEMPLATE
    from trainer.trials.trial_spec import PAPER_TRIAL
    from trainer.workers.worker import WorkerSpec

    gait = load_gait(DEFAULT_TEMPLATE)
    session = TrialSession(WorkerSpec(trial=PAPER_TRIAL.with_duration(1.0), gait_template=gait_to_dict(gait),
                                      rcssserver3d=str(REAL.executable), log_dir=str(tmp_path)))
    try:
        session.evaluate(gait.genes)
        first = session.real_server
        os.kill(first.pid, signal.SIGKILL)
        with pytest.raises(Exception) as failed:
            session.evaluate(gait.genes)
        cause = session.failure_cause(failed.value)
        assert cause.startswith(f"rcssserver3d pid {first.pid} (agents {first.agent_port}, monitor "
                                f"{first.monitor_port}) was killed by SIGKILL; its log {first.log_path}")
        what = session.recover(failed.value)
        second = session.real_server
        assert not Path(f"/proc/{first.pid}").exists()  # reaped: no zombie left
        assert second.pid != first.pid and second.run_dir != first.run_dir and first.log_path.exists()
        assert f"replaced by a new rcssserver3d (pid {second.pid}" in what
        assert not session.evaluate(gait.genes).fell
    finally:
        session.close()
    assert not second.alive()


TINY_REAL = ["--real-servers", "2", "--population", "6", "--generations", "2", "--trial-duration", "2",
             "--final-candidates", "2", "--final-repeats", "2", "--seed", "5"]


@needs_real
def test_a_train_run_replaces_a_real_server_killed_under_it_and_says_so_once(tmp_path: Path) -> None:
    import subprocess
    import sys

    run = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "agent.cli", "train", *TINY_REAL, "--out", str(run)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 300
        while len(_logged(run)) < 3 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        victim_dir, victim = sorted(_server_pids(run / "rcssserver3d").items())[0]
        os.kill(victim, signal.SIGKILL)
        out, err = proc.communicate(timeout=600)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 0, err
    warnings = [line for line in err.replace("\r", "\n").splitlines()
                if line.startswith("WARNING") and "rcssserver3d pid" in line]
    assert len(warnings) == 1, err
    assert f"rcssserver3d pid {victim} " in warnings[0] and "was killed by SIGKILL" in warnings[0]
    assert "replaced by a new rcssserver3d" in err
    assert len(list((run / "rcssserver3d").iterdir())) == 3  # the two first servers and the one that replaced one
    rows = _logged(run)
    assert len(rows) == 12 and all(r["end_reason"] != "error" for r in rows)
    assert "trials walked on: 2 real rcssserver3d servers" in out


@needs_real
def test_an_interrupted_real_server_run_resumes_on_real_servers_with_its_stored_settings(tmp_path: Path) -> None:
    import json
    import subprocess

    from interrupts import TFSWALK, interrupt_when

    run = tmp_path / "run"
    res = interrupt_when(["train", *TINY_REAL, "--out", str(run)], lambda: len(_logged(run)) >= 8, tmp_path,
                         limit_s=300)
    assert res.returncode == 130 and "Traceback" not in res.stderr and "KeyboardInterrupt" not in res.stderr
    assert res.stderr.rstrip().endswith(f"interrupted: continue with  tfswalk train --resume {run}")
    assert not _server_pids(run / "rcssserver3d")  # every server stopped with the run
    servers_before, logged_before = len(list((run / "rcssserver3d").iterdir())), len(_logged(run))
    again = subprocess.run(TFSWALK + ["train", "--resume", str(run)], capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    assert len(list((run / "rcssserver3d").iterdir())) == servers_before + 2  # the resume started two real servers
    walked = _logged(run)[logged_before:]
    assert walked and all(r["worker"] != "repeat" for r in walked)  # real trials: all walked
    candidates = json.loads((run / "final_candidates.json").read_text())
    assert len(candidates) == 2 and all(len(c["fitness"]) == 2 for c in candidates)  # the stored final settings
    assert "trials walked on: 2 real rcssserver3d servers" in again.stdout


@needs_real
def test_ctrl_c_of_evaluate_on_a_real_server_prints_the_finished_trials_mean(tmp_path: Path) -> None:
    from interrupts import interrupt_when

    gait = str(Path(__file__).resolve().parents[2] / "gaits" / "starter.yaml")
    res = interrupt_when(["evaluate", gait, "--real-server", "--repeats", "30", "--trial-duration", "2"],
                         lambda: "trial 1:" in (tmp_path / "stdout.txt").read_text(), tmp_path, limit_s=300)
    assert res.returncode == 130 and "Traceback" not in res.stderr and "Aborted!" not in res.stderr
    assert "mean over " in res.stdout and " of 30 (robot type 0): speed" in res.stdout
    assert res.stderr.strip().startswith("interrupted after ")


@needs_real
def test_a_relative_run_directory_is_made_absolute(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The server runs in its run directory: paths relative to the caller's folder would not be found there."""
    monkeypatch.chdir(tmp_path)
    with RealServer.start(REAL, run_dir="relative") as server:
        assert server.run_dir == tmp_path / "relative"
        assert process_listens_on(server.pid, server.agent_port, server.monitor_port)


def test_a_train_run_whose_real_servers_cannot_start_stops_with_their_log(tmp_path: Path) -> None:
    """An executable that exits at once: each worker tries a second server, gives up, and the run stops."""
    import subprocess
    import sys

    exe = tmp_path / "inst" / "bin" / "rcssserver3d"
    exe.parent.mkdir(parents=True)
    exe.write_text("#!/bin/sh\necho 'cannot open display: the reason is here'\nexit 3\n")
    exe.chmod(0o755)
    for rel in ("share/simspark/spark.rb", "share/rcssserver3d/rcssserver3d.rb"):
        (tmp_path / "inst" / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / "inst" / rel).write_text(STOCK_SERVER)
    res = subprocess.run([sys.executable, "-m", "agent.cli", "train", "--real-servers", "2", "--rcssserver3d",
                          str(exe), "--population", "4", "--generations", "1", "--trial-duration", "1",
                          "--out", str(tmp_path / "run")], capture_output=True, text=True, timeout=120)
    assert res.returncode == 1 and "Traceback" not in res.stderr
    assert "no server left:" in res.stderr and "exited with code 3 during start-up" in res.stderr
    assert "the reason is here" in res.stderr
    assert len(list((tmp_path / "run" / "rcssserver3d").iterdir())) == 4  # two tries per worker
