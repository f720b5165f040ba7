"""The stub's sync-mode handshake is the real server's, for every order and timing of scene, init
and (syn) that agents use: each pattern of trainer.instruments.handshake_probe replayed against the stub must
give what rcssserver3d 0.7.3 gave (tests/fixtures/handshake/, recorded with
``python bench/handshake_patterns.py --real --tries 3 --record``)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from server_stub.config import StubConfig
from server_stub.launcher import InProcessStub, StubProcess
from trainer.instruments.handshake_probe import PATTERNS, pattern_digest, run_pattern, summarise

FIXTURES = Path(__file__).parents[1] / "fixtures" / "handshake"


def recorded(name: str) -> dict:
    return json.loads((FIXTURES / f"{name}.json").read_text())


def test_every_pattern_has_a_real_server_recording_of_its_current_definition() -> None:
    assert sorted(p.stem for p in FIXTURES.glob("*.json")) == sorted(PATTERNS)
    for name in PATTERNS:
        assert recorded(name)["digest"] == pattern_digest(name), f"{name}: re-record it (bench/handshake_patterns.py)"


def _lost_a_drain_race(summary: dict) -> bool:
    """Some client read its first two perceptions in one receive and then waited for a third
    without (syn): the agent's own race, as on the real server (it loses it when the other agents
    pace the server faster than it reads), not the server's."""
    return any(not c["completed"] and any(n >= 2 for n in c["handshake"]) for c in summary["clients"].values())


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(PATTERNS))
def test_the_stub_answers_each_handshake_pattern_as_the_real_server(name: str) -> None:
    real = recorded(name)
    for _ in range(5):  # the agents' own race is lost now and then, on the real server too
        # a stub process of its own, as agents meet it (in this process the clients' threads would
        # share the interpreter with the server and wake late, which can reorder what they read)
        with StubProcess.start(extra_args=["--sync", "--no-vision"]) as stub:
            result = run_pattern(name, "127.0.0.1", stub.agent_port, deadline_s=12.0 if real["completed"] else 5.0)
        mine = summarise(result)
        if not _lost_a_drain_race(mine):
            break
    assert mine["completed"] == (real["completed"] == real["tries"]), mine
    for client, want in real["clients"].items():
        got = mine["clients"][client]
        assert got["handshake"] == want["handshake"], client
        assert got["lockstep_cycles"] == want["lockstep_cycles"], client
        assert got["team_reported"] == want["team_reported"], client
        assert (got["lockstep_frames"][:1] or [0]) == [want["lockstep_first_frames"]], client
        # the real server's 1 s read time-outs: as many whole seconds of waiting before the first
        # perception (the real server also spends ~0.3 s importing the robot's scene)
        lo, _, hi = want["first_perception_wall_s"]
        assert math.floor(lo) <= got["first_perception_wall_s"] <= hi + 0.5, client


def test_an_fcp_style_agent_that_blocks_after_scene_and_init_gets_two_perceptions_without_syn() -> None:
    # the deadlock of the old stub: it sent 4 perceptions at once, the agent read them all, sent
    # init and waited for another one while the stub waited for its (syn)
    with InProcessStub(StubConfig(agent_port=0, monitor_port=0, sync=True, vision=False)) as stub:
        result = run_pattern("block_drain", "127.0.0.1", stub.agent_port, deadline_s=8.0)
    log = result.clients[0]
    assert result.completed, log.error
    assert [len(r.times_s) for r in log.receives[:2]] == [1, 1]
    assert 1.9 < log.receives[0].wall_s < 3.0  # two silent cycles of 1 s each before the first one
    assert log.receives[1].wall_s - log.receives[0].wall_s < 0.5  # the second answers the init at once
