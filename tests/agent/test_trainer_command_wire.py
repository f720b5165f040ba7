"""Trainer commands both ways (agent/protocol/trainer_commands.py): build -> parse gives the values built,
and the commands sent to the real 0.7.3 server (tests/fixtures/trainer_effects.txt) parse and build back
to the same text."""

from __future__ import annotations

import pytest
from captures import FIXTURES, monitor_frames  # noqa: E402

from agent.protocol.play_modes import PLAY_MODES
from agent.protocol.sexp import parse
from agent.protocol.trainer_commands import (
    DEFAULT_SETTLE_CYCLES,
    DROP_BALL,
    KILL_SIM,
    REQ_FULL_STATE,
    AgentCommand,
    AgentTarget,
    BallCommand,
    DropBallCommand,
    KickOffCommand,
    KillCommand,
    KillSimCommand,
    PlayModeCommand,
    ReposCommand,
    ReqFullStateCommand,
    RestoreStateCommand,
    SaveStateCommand,
    ScoreCommand,
    SelectCommand,
    StandResetCommand,
    TimeCommand,
    TrainerCommand,
    TrainerCommandError,
    TrainerCommandSyntaxError,
    agent_move_command,
    agent_pos_command,
    ball_command,
    kick_off_command,
    kill_command,
    parse_trainer_command,
    play_mode_command,
    repos_command,
    restore_state_command,
    save_state_command,
    score_command,
    select_command,
    stand_reset_command,
    time_command,
)


def _parsed(text: str) -> TrainerCommand:
    (expr,) = parse(text)
    return parse_trainer_command(expr)


def _captured_commands() -> list[str]:
    """The trainer commands sent to the real server, in order (the '>>>' lines of trainer_effects.txt)."""
    lines = (FIXTURES / "trainer_effects.txt").read_text().splitlines()
    return [line[len(">>> "):] for line in lines if line.startswith(">>> ")]


def _rebuilt(command: TrainerCommand) -> str:
    """The text the builders write for a parsed command (the inverse of the parser)."""
    match command:
        case AgentCommand(target=t, pos_m=pos, move=None, malformed=None) if pos is not None:
            return agent_pos_command(t.unum, t.team, *pos)
        case AgentCommand(target=t, pos_m=None, move=move, malformed=None) if move is not None:
            return agent_move_command(t.unum, t.team, *move)
        case BallCommand(pos_m=pos, vel_m_s=vel):
            return ball_command(pos, vel)
        case PlayModeCommand(name=name):
            return play_mode_command(name)
        case KickOffCommand(team=team):
            return kick_off_command(team)
        case DropBallCommand():
            return DROP_BALL
        case TimeCommand(game_time_s=t_s):
            return time_command(t_s)
        case ScoreCommand(left=left, right=right):
            return score_command(left, right)
        case ReqFullStateCommand():
            return REQ_FULL_STATE
        case ReposCommand(target=t):
            return repos_command(t.unum, t.team) if t is not None else repos_command()
        case SelectCommand(target=t, clear=False, malformed=None) if t is not None:
            return select_command(t.unum, t.team)
        case KillCommand(target=t):
            return kill_command(t.unum, t.team) if t is not None else kill_command()
        case KillSimCommand():
            return KILL_SIM
    raise AssertionError(f"no builder for {command!r}")


def test_every_command_sent_to_the_real_server_parses_and_builds_back_to_the_same_text() -> None:
    captured = _captured_commands()
    assert len(captured) == 22 and captured[-1] == "(killsim)"  # the README's list
    for text in captured:
        assert _rebuilt(_parsed(text)) == text


def test_the_captured_commands_parse_to_the_values_the_real_server_applied() -> None:
    by_text = {text: _parsed(text) for text in _captured_commands()}
    left_1 = AgentTarget(1, "Left")
    assert by_text["(agent (unum 1)(team Left)(pos 1.5 -1 0.4))"] == AgentCommand(left_1, pos_m=(1.5, -1.0, 0.4))
    assert by_text["(agent (unum 1)(team Left)(move -1 1 0.4 90))"] == AgentCommand(left_1,
                                                                                   move=(-1.0, 1.0, 0.4, 90.0))
    assert by_text["(ball (pos 2 2 0.5))"] == BallCommand((2.0, 2.0, 0.5), None)  # pos alone: velocity kept
    assert by_text["(ball (vel 0 0 0))"] == BallCommand(None, (0.0, 0.0, 0.0))
    assert by_text["(score (left 2)(right 1))"] == ScoreCommand(2, 1)
    assert by_text["(time 100)"] == TimeCommand(100.0)
    assert by_text["(select (unum 1)(team Left))"] == SelectCommand(target=left_1)
    assert by_text["(kill (unum 1)(team Left))"] == KillCommand(left_1)
    assert by_text["(killsim)"] == KillSimCommand()


def test_every_play_mode_of_the_captured_stream_builds_and_parses_back() -> None:
    predicates = parse(monitor_frames()[0])[0]
    (captured_modes,) = [p[1:] for p in predicates if isinstance(p, list) and p[0] == "play_modes"]
    assert tuple(captured_modes) == PLAY_MODES  # the builder's default list is the real server's
    for name in captured_modes:
        assert _parsed(play_mode_command(name)) == PlayModeCommand(name)


@pytest.mark.parametrize(("built", "expected"), [
    (agent_pos_command(3, "right", -0.125, 9.5, 0.4), AgentCommand(AgentTarget(3, "Right"), pos_m=(-0.125, 9.5, 0.4))),
    (agent_move_command(11, "l", 1, 2, 0.4, -135.5),
     AgentCommand(AgentTarget(11, "Left"), move=(1.0, 2.0, 0.4, -135.5))),
    (ball_command((14, 9, 0.042), (0, 0, 0)), BallCommand((14.0, 9.0, 0.042), (0.0, 0.0, 0.0))),
    (kick_off_command("none"), KickOffCommand("None")),
    (time_command(0.0), TimeCommand(0.0)),
    (score_command(0, 7), ScoreCommand(0, 7)),
    (select_command(), SelectCommand()),
    (select_command(-1), SelectCommand(clear=True)),
    (kill_command(), KillCommand(None)),
    (repos_command(2, "Right"), ReposCommand(AgentTarget(2, "Right"))),
    (save_state_command("start"), SaveStateCommand("start")),
    (restore_state_command("start"), RestoreStateCommand("start")),
])
def test_built_commands_parse_to_the_values_built(built: str, expected: TrainerCommand) -> None:
    assert _parsed(built) == expected


def test_the_stand_reset_round_trips_every_value_at_full_precision() -> None:
    joints = {"rlj3": -25.000000000000004, "llj3": 10.1234567891}
    text = stand_reset_command("s", 1, "Left", -21.0, -21.000000123, 135.0, joints, 50, (14.0, -9.0, 0.042))
    assert "(pos -21.0 -21.000000123)" in text and "(llj3 10.1234567891)" in text and "(settle 50)" in text
    assert _parsed(text) == StandResetCommand("s", AgentTarget(1, "Left"), -21.0, -21.000000123, 135.0, 50,
                                              (14.0, -9.0, 0.042), joints)


def test_the_stand_reset_defaults_to_50_settle_cycles_without_ball() -> None:
    parsed = _parsed("(tfswalkStandReset s (unum 1)(team Left)(pos 0 0)(rot 0))")
    assert parsed == StandResetCommand("s", AgentTarget(1, "Left"), 0.0, 0.0, 0.0, DEFAULT_SETTLE_CYCLES, None, {})


def test_agent_parts_are_read_in_the_fixed_order_and_a_malformed_part_keeps_the_ones_before() -> None:
    parsed = _parsed("(agent (move 1 2 0.4 90) (team Right) (unum 2) (pos 3 3 0.4) (battery x))")
    assert isinstance(parsed, AgentCommand)
    assert (parsed.pos_m, parsed.move, parsed.battery) == ((3.0, 3.0, 0.4), (1.0, 2.0, 0.4, 90.0), None)
    assert parsed.malformed is not None and parsed.malformed.kind == "battery"


def test_a_select_of_an_invalid_target_is_carried_as_malformed() -> None:
    parsed = _parsed("(select (unum 1))")  # the server clears the selection
    assert isinstance(parsed, SelectCommand) and parsed.malformed is not None


@pytest.mark.parametrize(("text", "kind"), [
    ("(agent (unum 1) (pos 0 0 0.4))", "agent"),
    ("(agent (unum 1)(team Blue)(pos 0 0 0.4))", "agent"),
    ("(ball (pos 1 2))", "pos"),
    ("(ball (pos nan 0 0))", "pos"),
    ("(ball)", "ball"),
    ("(kickOff left)", "kickOff"),
    ("(score (left 1))", "score"),
    ("(tfswalkSaveState a b)", "tfswalkSaveState"),
    ("(tfswalkStandReset s (unum 1)(team Left)(pos 0 0)(rot 0)(settle 9999))", "tfswalkStandReset"),
    ("(tfswalkStandReset s (unum 1)(team Left)(pos 0 0)(rot 0)(joints llj3))", "joints"),
    ("(nosuchCommand 1)", "unknown:nosuchCommand"),
    ("((agent))", "malformed-command"),
])
def test_malformed_commands_raise_a_syntax_error_naming_the_part(text: str, kind: str) -> None:
    with pytest.raises(TrainerCommandSyntaxError) as info:
        _parsed(text)
    assert info.value.kind == kind


@pytest.mark.parametrize("build", [
    lambda: agent_pos_command(12, "Left", 0, 0, 0.4),
    lambda: agent_move_command(1, "Blue", 0, 0, 0.4, 0),
    lambda: ball_command((float("inf"), 0, 0)),
    lambda: play_mode_command("playon"),
    lambda: time_command(-1.0),
    lambda: score_command(-1, 0),
    lambda: select_command(1),
    lambda: save_state_command("two words"),
])
def test_builders_refuse_what_the_server_would_ignore(build) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(TrainerCommandError):
        build()
