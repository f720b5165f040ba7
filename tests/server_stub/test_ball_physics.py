"""The ball's in-play physics (server_stub/physics/ball.py): SimSpark's drag and bouncy contact from
the first touch or launch on, the resting contact of the committed runs while it is only parked."""

from __future__ import annotations

import numpy as np

from server_stub.physics.params import DEFAULT_PHYSICS, RESTING_BALL_SOLREF
from server_stub.physics.world import NaoWorld


def test_a_parked_ball_keeps_the_resting_contact_and_no_drag() -> None:
    w = NaoWorld()
    w.add_robot(0, (-8.0, 5.0, 0.4))
    w.set_ball((14.0, -9.0, 0.042), (0.0, 0.0, 0.0))
    for _ in range(30):
        w.step_cycle()
    assert not w.ball_in_play
    assert tuple(w.model.geom_solref[w._ball_geom]) == RESTING_BALL_SOLREF
    assert not w.model.dof_damping[w._ball_dadr:w._ball_dadr + 6].any()


def test_a_launched_ball_is_in_play_with_simspark_drag_until_it_is_put_down_at_rest() -> None:
    w = NaoWorld()
    w.add_robot(0, (-8.0, 5.0, 0.4))
    w.set_ball((0.0, -5.0, 0.042), (1.0, 0.0, 0.0))
    assert w.ball_in_play
    damping = w.model.dof_damping[w._ball_dadr:w._ball_dadr + 6]
    assert np.allclose(damping[:3], DEFAULT_PHYSICS.ball_linear_drag_n_s_m)
    assert np.allclose(damping[3:], DEFAULT_PHYSICS.ball_angular_drag_n_m_s)
    for _ in range(150):
        w.step_cycle()
    assert 0.55 < w.ball_pos_m[0] < 0.8  # rcssserver3d 0.7.3: 0.68 m
    w.set_ball((0.0, -5.0, 0.042), (0.0, 0.0, 0.0))
    assert not w.ball_in_play


def test_a_robot_that_touches_the_ball_puts_it_in_play_and_a_snapshot_keeps_that() -> None:
    w = NaoWorld()
    rid = w.add_robot(0, (0.0, 0.0, 0.4))  # built on the centre spot, on top of the ball
    for _ in range(40):
        w.step_cycle()
    assert w.ball_in_play
    state = w.save_state()
    w.stand_reset(rid, {}, (-21.0, -21.0), -45.0, settle_cycles=0)
    assert not w.ball_in_play  # the reset of a one-robot world puts the ball back at rest
    w.restore_state(state)
    assert w.ball_in_play
