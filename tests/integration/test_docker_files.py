"""The container files, checked without a container engine: they parse, every path they copy
exists, and every entry point they call exists and prints its help. The rcssserver3d image's
entry point script is run for real: its configuration writer on small stand-in scripts, its
supervision of a stand-in server that, like rcssserver3d, ignores SIGTERM."""

from __future__ import annotations

import json
import os
import re
import shlex
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

from agent.cli import main as tfswalk

ROOT = Path(__file__).resolve().parents[2]
DOCKERFILE = ROOT / "docker" / "Dockerfile"
RCSS_DOCKERFILE = ROOT / "docker" / "rcssserver3d.Dockerfile"
ENTRYPOINT = ROOT / "docker" / "rcssserver3d-entrypoint.sh"
COMPOSE = ROOT / "docker" / "compose.yaml"
KNOWN_INSTRUCTIONS = {"FROM", "WORKDIR", "COPY", "RUN", "ENV", "USER", "EXPOSE", "ENTRYPOINT", "CMD", "ARG", "LABEL"}
RELEASE_COMMIT = "e1f3c0afbe4d1bf9f721cb16349bfad8348e8c70"  # rcssserver3d-0.7.3, simspark 0.3.2


def _instructions(path: Path = DOCKERFILE) -> list[tuple[str, str]]:
    """(INSTRUCTION, arguments) of a Dockerfile, continuation lines joined."""
    out: list[tuple[str, str]] = []
    pending = ""
    for raw in path.read_text().splitlines():
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if line.endswith("\\"):
            pending += line[:-1] + " "
            continue
        line = pending + line
        pending = ""
        word, _, rest = line.partition(" ")
        out.append((word.upper(), rest.strip()))
    assert not pending, "the Dockerfile ends inside a continued line"
    return out


def test_the_dockerfile_uses_only_known_instructions_and_two_stages() -> None:
    ins = _instructions()
    assert {w for w, _ in ins} <= KNOWN_INSTRUCTIONS
    froms = [a for w, a in ins if w == "FROM"]
    assert len(froms) == 2 and all("python:3.11-slim" in f for f in froms)


def test_every_path_the_dockerfile_copies_from_the_build_context_exists() -> None:
    for word, args in _instructions():
        if word != "COPY" or args.startswith("--from"):
            continue
        *sources, _dest = shlex.split(args)
        for src in sources:
            assert (ROOT / src).exists(), f"COPY source {src} is missing"


def test_the_final_image_runs_as_a_non_root_user_with_tfswalk_as_entry_point() -> None:
    ins = _instructions()
    final = ins[max(i for i, (w, _) in enumerate(ins) if w == "FROM"):]
    users = [a for w, a in final if w == "USER"]
    assert users and users[-1] not in ("root", "0")
    entry = [a for w, a in final if w == "ENTRYPOINT"]
    assert entry and '"tfswalk"' in entry[-1]
    assert not any(w == "RUN" and ("apt-get install" in a or "gcc" in a) for w, a in final), "build tools in image"


def test_the_compose_file_parses_and_its_build_context_exists() -> None:
    spec = yaml.safe_load(COMPOSE.read_text())
    services = spec["services"]
    assert {"stub1", "stub2", "trainer"} <= set(services)
    build = services["stub1"]["build"]
    assert (COMPOSE.parent / build["context"] / build["dockerfile"]).resolve() == DOCKERFILE


def _compose_commands() -> list[list[str]]:
    spec = yaml.safe_load(COMPOSE.read_text())
    return [s["command"] for s in spec["services"].values() if "command" in s]


@pytest.mark.parametrize("command", _compose_commands(), ids=lambda c: " ".join(c[:2]))
def test_every_command_the_compose_file_runs_exists_and_prints_help(command: list[str]) -> None:
    result = CliRunner().invoke(tfswalk, [command[0], "--help"])
    assert result.exit_code == 0, result.output
    assert "Usage:" in result.output


@pytest.mark.parametrize("command", _compose_commands(), ids=lambda c: " ".join(c[:2]))
def test_every_option_the_compose_file_passes_is_accepted(command: list[str]) -> None:
    help_text = CliRunner().invoke(tfswalk, [command[0], "--help"]).output
    for arg in command[1:]:
        if arg.startswith("--"):
            assert arg in help_text, f"{command[0]} has no option {arg}"


def test_the_image_default_command_prints_help() -> None:
    result = CliRunner().invoke(tfswalk, ["--help"])
    assert result.exit_code == 0 and "train" in result.output and "stub" in result.output


# --- the rcssserver3d image: docker/rcssserver3d.Dockerfile and its entry point ---------------

def _final_stage(path: Path) -> list[tuple[str, str]]:
    ins = _instructions(path)
    return ins[max(i for i, (w, _) in enumerate(ins) if w == "FROM"):]


def test_the_rcssserver3d_dockerfile_has_a_build_and_a_runtime_stage() -> None:
    ins = _instructions(RCSS_DOCKERFILE)
    assert {w for w, _ in ins} <= KNOWN_INSTRUCTIONS
    froms = [a for w, a in ins if w == "FROM"]
    assert len(froms) == 2 and all(f.startswith("debian:bookworm") for f in froms)
    assert froms[0].endswith(" AS build")
    assert any(w == "COPY" and a.startswith("--from=build ") for w, a in _final_stage(RCSS_DOCKERFILE))


def test_the_rcssserver3d_dockerfile_builds_the_pinned_release_commit() -> None:
    ins = _instructions(RCSS_DOCKERFILE)
    args = [a for w, a in ins if w == "ARG"]
    assert f"SIMSPARK_COMMIT={RELEASE_COMMIT}" in args
    assert "SIMSPARK_REPO=https://github.com/BerlinUnited/SimSpark-SPL" in args
    runs = " ".join(a for w, a in ins if w == "RUN")
    assert 'checkout -q "$SIMSPARK_COMMIT"' in runs
    assert 'test "$(git rev-parse HEAD)" = "$SIMSPARK_COMMIT"' in runs
    # spark first, then rcssserver3d against it, Release, into one prefix; Qt GUI off.
    assert "for part in spark rcssserver3d" in runs
    for flag in ("-DCMAKE_BUILD_TYPE=Release", '-DCMAKE_INSTALL_PREFIX="$PREFIX"',
                 '-DCMAKE_PREFIX_PATH="$PREFIX"', "-DBUILD_CARBON=OFF"):
        assert flag in runs
    for cmake_file in ("spark/CMakeLists.txt", "spark/plugin/CMakeLists.txt", "rcssserver3d/CMakeLists.txt"):
        assert cmake_file in runs
    # In a container the server must listen on every interface: the stock listener stays.
    assert "INADDR_LOOPBACK" not in RCSS_DOCKERFILE.read_text()
    assert "netcontrol" not in RCSS_DOCKERFILE.read_text()


def test_the_rcssserver3d_image_runs_its_entry_point_as_a_non_root_user_without_build_tools() -> None:
    final = _final_stage(RCSS_DOCKERFILE)
    users = [a for w, a in final if w == "USER"]
    assert users and users[-1] not in ("root", "0")
    installs = " ".join(a for w, a in final if w == "RUN" and "apt-get install" in a)
    assert installs, "the runtime stage installs no run-time libraries"
    for tool in ("cmake", "g++", "gcc", "make ", "git", "-dev"):
        assert tool not in installs, f"build tool {tool!r} in the runtime stage"
    copies = [shlex.split(a) for w, a in final if w == "COPY" and not a.startswith("--from")]
    assert ["docker/rcssserver3d-entrypoint.sh", "/usr/local/bin/rcssserver3d-entrypoint"] in copies
    for *sources, _dest in copies:
        for src in sources:
            assert (ROOT / src).exists(), f"COPY source {src} is missing"
    entry = [a for w, a in final if w == "ENTRYPOINT"]
    assert entry and entry[-1] == '["/usr/local/bin/rcssserver3d-entrypoint"]'
    env = " ".join(a for w, a in final if w == "ENV")
    assert "LD_LIBRARY_PATH=${PREFIX}/lib/simspark:${PREFIX}/lib/rcssserver3d" in env
    assert "RCSS_MODE=sync" in env and "RCSS_RULES=trial" in env
    assert "EXPOSE" in {w for w, _ in final} and "3100 3200" in dict(final)["EXPOSE"]


def test_the_compose_profile_builds_the_rcssserver3d_image() -> None:
    services = yaml.safe_load(COMPOSE.read_text())["services"]
    server = services["rcssserver3d"]
    assert server["profiles"] == ["rcssserver3d"]
    assert server["image"] == "tfswalk-rcssserver3d:0.7.3"
    build = server["build"]
    assert (COMPOSE.parent / build["context"] / build["dockerfile"]).resolve() == RCSS_DOCKERFILE
    assert "RCSSSERVER3D_IMAGE" not in COMPOSE.read_text()
    trainer = services["trainer-rcssserver3d"]
    assert trainer["profiles"] == ["rcssserver3d"] and trainer["depends_on"] == ["rcssserver3d"]
    assert "rcssserver3d:3100:3200" in trainer["command"]
    for stub in ("stub1", "stub2", "trainer"):
        assert "profiles" not in services[stub]


_SHELLS = [s for s in ("sh", "dash", "bash") if shutil.which(s)]


@pytest.mark.parametrize("shell", _SHELLS)
def test_the_entry_point_script_parses(shell: str) -> None:
    result = subprocess.run([shell, "-n", str(ENTRYPOINT)], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert ENTRYPOINT.read_text().startswith("#!/bin/sh\n")
    assert os.access(ENTRYPOINT, os.X_OK)


# Stand-ins for the installed scripts: the anchor lines as 0.7.3 has them, and a few others.
FAKE_SPARK_RB = """\
# spark.rb
$agentStep = 0.02
$agentSyncMode = false
$threadedAgentControl = true
$monitorMultiThreadedMode = false
$serverMultiThreadedMode = true
def sparkSetupServer()
  print "setup\\n"
end
"""
FAKE_RCSS_RB = """\
# rcssserver3d.rb
$recordLogfile = false
$enableRealTimeMode = true

sparkSetupServer()
if ($enableRealTimeMode)
  sparkSetupTimer()
end
run "naosoccersim.rb"
"""
TRIAL_RULES = [
    "addSoccerVar('AutomaticKickOff', false)",
    "addSoccerVar('WaitBeforeKickOff', 1.0e9)",
    "addSoccerVar('StartAnyFieldPosition', true)",
    "addSoccerVar('BeamNoiseXY', 0.0)",
    "addSoccerVar('BeamNoiseAngle', 0.0)",
    "addSoccerVar('RuleHalfTime', 1.0e7)",
    "addSoccerVar('NotStandingMaxTime', 1.0e6)",
    "addSoccerVar('GoalieNotStandingMaxTime', 1.0e6)",
    "addSoccerVar('GroundMaxTime', 1.0e6)",
    "addSoccerVar('GoalieGroundMaxTime', 1.0e6)",
    "addSoccerVar('MaxPlayersInsideOwnArea', 11)",
    "addSoccerVar('MaxTouchGroupSize', 22)",
    "addSoccerVar('UseCharging', false)",
    "addSoccerVar('FoulOnSelfCollisions', false)",
    "addSoccerVar('PrintSelfCollisions', false)",
]


def _stock(tmp_path: Path, spark: str = FAKE_SPARK_RB, rcss: str = FAKE_RCSS_RB) -> tuple[Path, Path]:
    spark_rb, rcss_rb = tmp_path / "stock-spark.rb", tmp_path / "stock-rcssserver3d.rb"
    spark_rb.write_text(spark)
    rcss_rb.write_text(rcss)
    return spark_rb, rcss_rb


def _write_config(out: Path, spark_rb: Path, rcss_rb: Path, **env: str) -> subprocess.CompletedProcess[str]:
    environ = {k: v for k, v in os.environ.items() if not k.startswith("RCSS_")} | env
    return subprocess.run([str(ENTRYPOINT), "--write-config", str(out), str(spark_rb), str(rcss_rb)],
                          capture_output=True, text=True, env=environ, timeout=30)


def _code(path: Path) -> list[str]:
    """The lines of a generated script, less comments and blank lines."""
    return [line for line in path.read_text().splitlines() if line.strip() and not line.startswith("#")]


def test_the_default_config_is_sync_mode_without_real_time_and_trial_rules(tmp_path: Path) -> None:
    spark_rb, rcss_rb = _stock(tmp_path)
    out = tmp_path / "run"
    result = _write_config(out, spark_rb, rcss_rb)
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in out.iterdir()) == ["rcssserver3d.rb", "spark.rb"]
    # The installed (stock) scripts are never edited.
    assert spark_rb.read_text() == FAKE_SPARK_RB and rcss_rb.read_text() == FAKE_RCSS_RB

    expected_spark = [line for line in FAKE_SPARK_RB.splitlines() if not line.startswith("#")]
    expected_spark[expected_spark.index("$threadedAgentControl = true")] = "$threadedAgentControl = false"
    expected_spark[expected_spark.index("$serverMultiThreadedMode = true")] = "$serverMultiThreadedMode = false"
    assert _code(out / "spark.rb") == expected_spark

    code = _code(out / "rcssserver3d.rb")
    assert code[:6] == [
        "$recordLogfile = false",
        "$enableRealTimeMode = false",
        "$agentSyncMode = true",  # right before sparkSetupServer(): spark.rb has set it already
        "sparkSetupServer()",
        "if ($enableRealTimeMode)",
        "  sparkSetupTimer()",
    ]
    assert code[6:8] == ["end", 'run "naosoccersim.rb"']
    assert code[8:] == TRIAL_RULES  # appended at the very end, after the soccer simulation is set up
    assert "$enableRealTimeMode = true" not in code


def test_realtime_mode_and_standard_rules_keep_the_stock_timing_and_rules(tmp_path: Path) -> None:
    spark_rb, rcss_rb = _stock(tmp_path)
    out = tmp_path / "run"
    result = _write_config(out, spark_rb, rcss_rb, RCSS_MODE="realtime", RCSS_RULES="standard")
    assert result.returncode == 0, result.stderr
    code = _code(out / "rcssserver3d.rb")
    stock = [line for line in FAKE_RCSS_RB.splitlines() if line.strip() and not line.startswith("#")]
    at = stock.index("sparkSetupServer()")
    assert code == stock[:at] + ["$agentSyncMode = false"] + stock[at:]
    assert not any("addSoccerVar" in line for line in code)
    # spark.rb gets the two threading fixes in every mode.
    spark = _code(out / "spark.rb")
    assert "$threadedAgentControl = false" in spark and "$serverMultiThreadedMode = false" in spark


def test_sync_mode_with_standard_rules_and_realtime_with_trial_rules_combine(tmp_path: Path) -> None:
    spark_rb, rcss_rb = _stock(tmp_path)
    result = _write_config(tmp_path / "a", spark_rb, rcss_rb, RCSS_MODE="sync", RCSS_RULES="standard")
    assert result.returncode == 0, result.stderr
    code = _code(tmp_path / "a" / "rcssserver3d.rb")
    assert "$agentSyncMode = true" in code and "$enableRealTimeMode = false" in code
    assert not any("addSoccerVar" in line for line in code)
    result = _write_config(tmp_path / "b", spark_rb, rcss_rb, RCSS_MODE="realtime", RCSS_RULES="trial")
    assert result.returncode == 0, result.stderr
    code = _code(tmp_path / "b" / "rcssserver3d.rb")
    assert "$agentSyncMode = false" in code and "$enableRealTimeMode = true" in code
    assert code[-len(TRIAL_RULES):] == TRIAL_RULES


@pytest.mark.parametrize("env", [{"RCSS_MODE": "fast"}, {"RCSS_RULES": "lenient"}])
def test_an_unknown_mode_or_rule_set_is_refused_before_anything_is_written(tmp_path: Path, env: dict) -> None:
    spark_rb, rcss_rb = _stock(tmp_path)
    out = tmp_path / "run"
    result = _write_config(out, spark_rb, rcss_rb, **env)
    assert result.returncode != 0
    assert next(iter(env)) in result.stderr
    assert not out.exists()


@pytest.mark.parametrize("which, drop", [
    ("spark", "$threadedAgentControl = true"),
    ("spark", "$serverMultiThreadedMode = true"),
    ("rcss", "$enableRealTimeMode = true"),
    ("rcss", "sparkSetupServer()"),
])
def test_a_stock_script_without_an_anchor_line_is_an_error_not_a_silent_no_op(
        tmp_path: Path, which: str, drop: str) -> None:
    spark, rcss = FAKE_SPARK_RB, FAKE_RCSS_RB
    if which == "spark":
        spark = spark.replace(drop + "\n", "")
    else:
        rcss = rcss.replace(drop + "\n", "")
    spark_rb, rcss_rb = _stock(tmp_path, spark, rcss)
    out = tmp_path / "run"
    result = _write_config(out, spark_rb, rcss_rb)
    assert result.returncode != 0
    assert "has no" in result.stderr
    assert list(out.iterdir()) == []  # neither a half-written copy nor a temporary file is left


@pytest.mark.skipif(shutil.which("ruby") is None, reason="ruby is not installed")
def test_the_generated_scripts_are_valid_ruby(tmp_path: Path) -> None:
    spark_rb, rcss_rb = _stock(tmp_path)
    out = tmp_path / "run"
    assert _write_config(out, spark_rb, rcss_rb).returncode == 0
    for script in ("spark.rb", "rcssserver3d.rb"):
        result = subprocess.run(["ruby", "-c", str(out / script)], capture_output=True, text=True)
        assert result.returncode == 0, result.stderr


# A stand-in server that behaves like rcssserver3d towards signals: SIGTERM is ignored, SIGINT
# ends it cleanly. It records its arguments, working directory and library path.
FAKE_SERVER = """\
#!{python}
import json, os, signal, sys, time
record = os.path.join(os.path.dirname(os.path.abspath(__file__)), "record")
signal.signal(signal.SIGTERM, signal.SIG_IGN)
def stop(signum, frame):
    with open(record + ".signal", "w") as f:
        f.write(signal.Signals(signum).name)
    sys.exit(0)
signal.signal(signal.SIGINT, stop)
with open(record + ".tmp", "w") as f:
    json.dump({{"pid": os.getpid(), "argv": sys.argv[1:], "cwd": os.getcwd(),
               "ld": os.environ.get("LD_LIBRARY_PATH", "")}}, f)
os.rename(record + ".tmp", record + ".json")
deadline = time.monotonic() + 60
while time.monotonic() < deadline:
    time.sleep(0.05)
sys.exit(3)
"""


def _fake_prefix(tmp_path: Path) -> Path:
    prefix = tmp_path / "prefix"
    (prefix / "bin").mkdir(parents=True)
    (prefix / "share" / "simspark").mkdir(parents=True)
    (prefix / "share" / "rcssserver3d").mkdir(parents=True)
    (prefix / "share" / "simspark" / "spark.rb").write_text(FAKE_SPARK_RB)
    (prefix / "share" / "rcssserver3d" / "rcssserver3d.rb").write_text(FAKE_RCSS_RB)
    server = prefix / "bin" / "rcssserver3d"
    server.write_text(FAKE_SERVER.format(python=sys.executable))
    server.chmod(0o755)
    return prefix


def _wait_for(path: Path, seconds: float = 15.0) -> None:
    deadline = time.monotonic() + seconds
    while not path.exists():
        assert time.monotonic() < deadline, f"{path.name} did not appear within {seconds} s"
        time.sleep(0.05)


@pytest.mark.parametrize("shell", [s for s in _SHELLS if s != "sh"] or ["sh"])
@pytest.mark.parametrize("stop_signal", [signal.SIGTERM, signal.SIGINT], ids=lambda s: s.name)
def test_the_entry_point_starts_the_server_and_turns_docker_stop_into_sigint(
        tmp_path: Path, shell: str, stop_signal: signal.Signals) -> None:
    prefix = _fake_prefix(tmp_path)
    home = tmp_path / "home"
    home.mkdir()
    env = {k: v for k, v in os.environ.items() if not k.startswith("RCSS_") and k != "LD_LIBRARY_PATH"}
    env |= {"HOME": str(home), "RCSS_PREFIX": str(prefix), "RCSS_AGENT_PORT": "4100"}
    # a shell started with SIGINT ignored (as children of a test run can be) may not trap it (POSIX):
    # start it with the default disposition, as docker starts its entry point
    proc = subprocess.Popen([shell, str(ENTRYPOINT), "--extra", "arg"], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        _wait_for(prefix / "bin" / "record.json")
        record = json.loads((prefix / "bin" / "record.json").read_text())
        conf = home / ".simspark"
        assert record["argv"] == ["--init-script-prefix", str(conf), "--script-path", str(conf / "rcssserver3d.rb"),
                                  "--agent-port", "4100", "--server-port", "3200", "--extra", "arg"]
        assert record["cwd"] == str(home)
        assert record["ld"] == f"{prefix}/lib/simspark:{prefix}/lib/rcssserver3d"
        assert "$agentSyncMode = true" in _code(conf / "rcssserver3d.rb")
        assert "$threadedAgentControl = false" in _code(conf / "spark.rb")
        assert (prefix / "share" / "simspark" / "spark.rb").read_text() == FAKE_SPARK_RB
        proc.send_signal(stop_signal)
        output, _ = proc.communicate(timeout=60)  # generous: CI machines can be loaded
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        record_file = prefix / "bin" / "record.json"
        if record_file.exists() and not (prefix / "bin" / "record.signal").exists():
            try:  # a server the entry point failed to stop
                os.kill(json.loads(record_file.read_text())["pid"], signal.SIGKILL)
            except ProcessLookupError:
                pass
    assert proc.returncode == 0, output
    assert (prefix / "bin" / "record.signal").read_text() == "SIGINT"
    assert re.search(r"mode=sync rules=trial, agents on 4100, monitors on 3200", output), output


def test_the_entry_point_passes_on_the_server_exit_status(tmp_path: Path) -> None:
    prefix = _fake_prefix(tmp_path)
    (prefix / "bin" / "rcssserver3d").write_text("#!/bin/sh\nexit 7\n")
    env = {k: v for k, v in os.environ.items() if not k.startswith("RCSS_")}
    env |= {"HOME": str(tmp_path), "RCSS_PREFIX": str(prefix)}
    result = subprocess.run([str(ENTRYPOINT)], env=env, capture_output=True, text=True, timeout=30)
    assert result.returncode == 7, result.stderr
