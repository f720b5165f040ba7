"""The parts behind StubServer, each on its own: hearing, teams and unums, placements."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import pytest

from server_stub.config import StubConfig
from server_stub.network.agent_port import BeamRequest
from server_stub.network.agent_record import AgentRecord
from server_stub.perception.hearing import HEAR_DISTANCE_M, hears_for
from server_stub.rules.game_state import StubGameState
from server_stub.rules.placement import beam_pose, init_yaw_deg
from server_stub.rules.teams import MAX_UNUM, claim_unum, init_position, release_team


def _rec(aid: int, side: str | None, unum: int | None, team: str | None = "T", robot: int | None = 0) -> AgentRecord:
    return AgentRecord(agent_id=aid, robot_id=robot if robot is None else aid, robot_type=0, unum=unum,
                       team_side=side, team_name=team, killed=False, connected_order=aid)


@dataclass
class _Conn:
    record: AgentRecord
    hear_credit: dict[str, int] = field(default_factory=lambda: {"team": 2, "opp": 2})


def test_a_speaker_hears_itself_first_and_a_listener_one_teammate_per_two_cycles() -> None:
    a, b, c = _Conn(_rec(0, "left", 1)), _Conn(_rec(1, "left", 2)), _Conn(_rec(2, "left", 3))
    pos = {0: (0.0, 0.0, 0.4), 1: (1.0, 0.0, 0.4), 2: (0.0, 1.0, 0.4)}
    conns = [a, b, c]
    heard = hears_for(conns, [(b, "hi"), (c, "yo")], 12.0, pos.__getitem__)
    assert heard[0] == ["(hear T 12.00 0.00 hi)"]  # the first speaker wins, direction +x = 0 deg
    assert heard[1] == ["(hear T 12.00 self hi)", "(hear T 12.00 135.00 yo)"]  # own message first
    again = hears_for(conns, [(c, "yo")], 12.02, pos.__getitem__)
    assert 0 not in again  # a's team credit is spent for one more cycle


def test_nothing_is_heard_beyond_the_hearing_distance_and_the_right_team_hears_in_its_frame() -> None:
    a, far, r = _Conn(_rec(0, "left", 1)), _Conn(_rec(1, "left", 2)), _Conn(_rec(2, "right", 1, "U"))
    pos = {0: (0.0, 0.0, 0.4), 1: (HEAR_DISTANCE_M + 1.0, 0.0, 0.4), 2: (0.0, -2.0, 0.4)}
    heard = hears_for([a, far, r], [(far, "x"), (a, "y")], 0.0, pos.__getitem__)
    assert heard[0] == ["(hear T 0.00 self y)"]
    assert heard[2] == ["(hear T 0.00 -90.00 y)"]  # a is at +y of r in the world: -y in r's turned frame


def test_unums_are_claimed_per_side_and_a_side_is_released_with_its_last_agent() -> None:
    agents = [_rec(0, "left", 1), _rec(1, "left", 2), _rec(2, "right", 1)]
    assert claim_unum(agents, "left", 0) == 3
    assert claim_unum(agents, "left", 2) is None and claim_unum(agents, "left", MAX_UNUM + 1) is None
    assert claim_unum(agents, "right", 2) == 2
    game = StubGameState()
    assert game.team_side_for("T") == "left" and game.team_side_for("U") == "right"
    release_team(agents[2], agents, game)
    assert (agents[2].team_side, agents[2].unum) == (None, None)
    assert game.team_side_for("V") == "right"  # the right side was free again


def test_init_positions_fill_columns_from_the_corner_and_mirror_for_the_right_team() -> None:
    assert init_position("left", 0) == pytest.approx((-14.2, 9.2, 0.4))
    assert init_position("left", 1) == pytest.approx((-14.2, 8.0, 0.4))
    assert init_position("right", 0) == pytest.approx((14.2, 9.2, 0.4))
    assert (init_yaw_deg("left"), init_yaw_deg("right")) == (-90.0, 90.0)


def test_a_beam_is_clamped_to_the_own_half_and_turned_for_the_right_team() -> None:
    cfg, rng = replace(StubConfig(), start_any_field_position=False), np.random.default_rng(0)  # stock 0.7.3
    assert beam_pose(BeamRequest(3.0, 12.0, 0.0), "left", cfg, rng) == ((0.0, 10.0, 0.4), -90.0)
    assert beam_pose(BeamRequest(-2.0, 1.0, 30.0), "right", cfg, rng) == ((2.0, -1.0, 0.4), 120.0)
