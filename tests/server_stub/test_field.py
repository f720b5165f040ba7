"""The field constants (agent.field) agree with the real server's stream and with every user.

The real server's numbers are read from its captured monitor stream
(``tests/fixtures/monitor_stream.txt``): the environment header and the static scene's
transforms of the goals and walls. The stub's MJCF, the vision landmarks and the trainer's
arena are then checked against the constants.
"""

from __future__ import annotations

import re
from pathlib import Path

import mujoco
import numpy as np
import pytest

from agent import field
from agent.robot_types import AGENT_RADIUS_M, MOTOR_MAX_TORQUE_NM
from server_stub.perception.vision import LANDMARKS_M
from server_stub.physics.model import RobotPlacement, build_scene
from trainer.trials.fitness import STANDARD_ARENA

FIXTURE = Path(__file__).parents[1] / "fixtures" / "monitor_stream.txt"
_NUM = r"(-?[0-9.e+-]+)"


@pytest.fixture(scope="module")
def first_frame() -> str:
    return FIXTURE.read_text().split("\n", 1)[0]


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(build_scene())


def _header_value(frame: str, name: str) -> float:
    match = re.search(rf"\({name} {_NUM}\)", frame)
    assert match is not None, name
    return float(match.group(1))


def _translations(frame: str, pattern: str) -> list[tuple[float, float, float]]:
    """Translations of the identity-rotation transforms whose text follows ``pattern``."""
    rx = re.compile(rf"\(nd TRF \(SLT 1 0 0 0 0 1 0 0 0 0 1 0 {_NUM} {_NUM} {_NUM} 1\)\)?{pattern}")
    return [(float(a), float(b), float(c)) for a, b, c in rx.findall(frame)]


def test_the_real_servers_header_has_the_same_field_ball_and_agent_numbers(first_frame: str) -> None:
    expected = {
        "FieldLength": field.FIELD_LENGTH_M, "FieldWidth": field.FIELD_WIDTH_M,
        "GoalWidth": field.GOAL_WIDTH_M, "GoalDepth": field.GOAL_DEPTH_M, "GoalHeight": field.GOAL_HEIGHT_M,
        "FreeKickDistance": field.FREE_KICK_DISTANCE_M, "AgentRadius": AGENT_RADIUS_M,
        "BallRadius": field.BALL_RADIUS_M, "BallMass": field.BALL_MASS_KG,
    }
    assert {name: _header_value(first_frame, name) for name in expected} == expected


def test_the_real_servers_goal_transforms_match_the_goal_constants(first_frame: str) -> None:
    goal = re.search(r"\(nd TRF \(SLT 1 0 0 0 0 1 0 0 0 0 1 0 (-15\.3) 0 (0\.4) 1\)", first_frame)
    assert goal is not None
    assert float(goal.group(1)) == -field.GOAL_CENTRE_X_M
    assert float(goal.group(2)) == field.GOAL_HEIGHT_M / 2
    # children of the goal transform (goal frame): posts, back wall, top plate, flags
    children = _translations(first_frame, r"")
    half_depth = field.GOAL_DEPTH_M / 2
    for expected in [(0.0, -field.GOAL_POST_CENTRE_Y_M, 0.0), (0.0, field.GOAL_POST_CENTRE_Y_M, 0.0),
                     (-field.GOAL_BACK_WALL_OFFSET_M, 0.0, 0.0),
                     (0.0, 0.0, field.GOAL_HEIGHT_M / 2 + field.GOAL_BAR_DIAMETER_M / 2),
                     (half_depth, field.GOAL_HALF_WIDTH_M, field.GOAL_HEIGHT_M / 2),
                     (half_depth, -field.GOAL_HALF_WIDTH_M, field.GOAL_HEIGHT_M / 2)]:
        assert any(np.allclose(c, expected, atol=5e-6) for c in children), expected


def test_the_real_servers_walls_match_the_wall_constants(first_frame: str) -> None:
    walls = _translations(first_frame, r"\(nd SMN \(setVisible 1\) \(load StdUnitBox\)")
    xs = sorted(x for x, y, _ in walls if y == 0.0)
    ys = sorted(y for x, y, _ in walls if x == 0.0)
    assert xs == pytest.approx([-field.WALL_CENTRE_X_M, field.WALL_CENTRE_X_M], abs=5e-6)
    assert ys == pytest.approx([-field.WALL_CENTRE_Y_M, field.WALL_CENTRE_Y_M], abs=5e-6)


def _box_extent(model: mujoco.MjModel, name: str) -> tuple[np.ndarray, np.ndarray]:
    g = model.geom(name)
    return g.pos - g.size, g.pos + g.size


def test_the_three_goal_half_widths_are_the_posts_inner_centre_and_outer_faces(model: mujoco.MjModel) -> None:
    for goal in ("goal_left", "goal_right"):
        lo, hi = _box_extent(model, f"{goal}_post_p")
        assert lo[1] == pytest.approx(field.GOAL_HALF_WIDTH_M)
        assert model.geom(f"{goal}_post_p").pos[1] == pytest.approx(field.GOAL_POST_CENTRE_Y_M)
        assert hi[1] == pytest.approx(field.GOAL_OUTER_HALF_WIDTH_M)
        lo_m, hi_m = _box_extent(model, f"{goal}_post_m")
        assert (hi_m[1], lo_m[1]) == pytest.approx((-field.GOAL_HALF_WIDTH_M, -field.GOAL_OUTER_HALF_WIDTH_M))
        top_lo, _ = _box_extent(model, f"{goal}_top")
        assert top_lo[2] == pytest.approx(field.GOAL_HEIGHT_M)


def test_the_trainers_arena_is_the_mjcf_walls_inner_faces_and_the_goals_bounding_boxes(
        model: mujoco.MjModel) -> None:
    assert STANDARD_ARENA.x_max == pytest.approx(_box_extent(model, "wall_right")[0][0])
    assert STANDARD_ARENA.x_min == pytest.approx(_box_extent(model, "wall_left")[1][0])
    assert STANDARD_ARENA.y_max == pytest.approx(_box_extent(model, "wall_top")[0][1])
    assert STANDARD_ARENA.y_min == pytest.approx(_box_extent(model, "wall_bottom")[1][1])
    boxes = []
    for goal in ("goal_right", "goal_left"):
        extents = [_box_extent(model, f"{goal}_{part}") for part in ("post_m", "post_p", "back", "top")]
        lo = np.min([e[0] for e in extents], axis=0)
        hi = np.max([e[1] for e in extents], axis=0)
        boxes.append((lo[0], hi[0], lo[1], hi[1]))
    assert np.allclose(STANDARD_ARENA.obstacles, boxes)


def test_the_seen_goal_flags_are_the_goal_mouths_top_corners(model: mujoco.MjModel) -> None:
    for name, goal, sign_x in (("G1L", "goal_left", -1), ("G2L", "goal_left", -1),
                               ("G1R", "goal_right", 1), ("G2R", "goal_right", 1)):
        x, y, z = LANDMARKS_M[name]
        post = model.geom(f"{goal}_post_{'p' if name[1] == '1' else 'm'}")
        front_x = post.pos[0] - sign_x * post.size[0]
        inner_y = post.pos[1] - np.sign(post.pos[1]) * post.size[1]
        assert (x, y, z) == pytest.approx((front_x, inner_y, _box_extent(model, f"{goal}_top")[0][2]))


def test_the_motor_rows_are_capped_at_the_robots_maximum_torque() -> None:
    one = mujoco.MjModel.from_xml_string(build_scene([RobotPlacement(robot_type=0, prefix="r0_")]))
    assert one.ntendon > 0
    assert np.all(one.tendon_frictionloss == MOTOR_MAX_TORQUE_NM)


def test_heading_to_yaw_is_the_move_convention() -> None:
    assert field.heading_to_yaw_deg(0.0) == -90.0  # facing +x
    assert field.heading_to_yaw_deg(90.0) == 0.0  # facing +y, the model's own front
