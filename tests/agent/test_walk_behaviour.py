"""Walk behaviour state machine (agent/behaviours/walk.py) and fall detection, with a fake world."""

from __future__ import annotations

import dataclasses
import math

import pytest
import yaml

from agent.behaviours.walk import WalkBehaviour
from agent.fall_detection import FallDetector, tilt_deg
from agent.gait.gait_file import Gait, load_gait, starter_gait_path
from agent.gait.tfs import gait_targets
from agent.robot_types import joints_for_type

DT = 0.02
UPRIGHT = (0.0, 0.0, 9.81)
ON_SIDE = (9.81, 0.0, 0.3)  # gravity along the torso x axis: lying on its side


class FakeWorld:
    """Kinematic joints with the server's pipeline delay; the test sets play mode and ACC."""

    def __init__(self, robot_type: int = 0) -> None:
        self.robot_type = robot_type
        self.sim_time_s = 100.0
        self.cycle = 0
        self.server_cycle = 0
        self.play_mode = "BeforeKickOff"
        self.game_time_s = 0.0
        self.joint_angles_deg = {j.perceptor: 0.0 for j in joints_for_type(robot_type)}
        self.joint_rates_deg_s = {k: 0.0 for k in self.joint_angles_deg}
        self.gyro_deg_s = (0.0, 0.0, 0.0)
        self.accel_m_s2 = UPRIGHT
        self.foot_forces: dict = {}
        self.resets = 0
        self._in_flight: dict[str, float] = {}

    def reset_history(self) -> None:
        self.resets += 1
        self.joint_rates_deg_s = {k: 0.0 for k in self.joint_angles_deg}

    def step(self, speeds_rad_s: dict[str, float]) -> None:
        """One physics step with the command in flight; ours becomes the next one in flight."""
        applied, self._in_flight = self._in_flight, dict(speeds_rad_s)
        for k, v in applied.items():
            d = math.degrees(v) * DT
            self.joint_angles_deg[k] += d
            self.joint_rates_deg_s[k] = d / DT
        self.sim_time_s = round(self.sim_time_s + DT, 2)
        self.cycle += 1
        self.server_cycle += 1


def _gait(**kw: float) -> Gait:
    g = load_gait(starter_gait_path())
    return dataclasses.replace(g, **kw) if kw else g


def _run(world: FakeWorld, beh: WalkBehaviour, n: int) -> list[dict[str, float]]:
    out = []
    for _ in range(n):
        a = beh.act(world)
        out.append(a.joint_speeds_rad_s)
        world.step(a.joint_speeds_rad_s)
    return out


def test_holds_the_stand_pose_before_play_on() -> None:
    w, beh = FakeWorld(), WalkBehaviour(_gait())
    _run(w, beh, 150)
    h, k = _gait().stand_hip_knee_deg
    assert not beh.walking and not beh.fallen
    assert beh.last_targets_deg["llj3"] == h and beh.last_targets_deg["rlj4"] == k
    assert beh.last_targets_deg["llj5"] == -(h + k)
    assert beh.last_targets_deg["raj1"] == -90.0 and beh.last_targets_deg["laj1"] == -90.0
    for name in ("llj3", "rlj4", "llj5", "raj1", "laj1", "hj1"):
        assert w.joint_angles_deg[name] == pytest.approx(beh.last_targets_deg[name], abs=0.05)
    assert w.resets == 0


def test_play_on_resets_phase_and_history_once_and_ramps_in() -> None:
    g = _gait(ramp_s=1.0)
    w, beh = FakeWorld(), WalkBehaviour(g)
    _run(w, beh, 20)
    w.play_mode = "PlayOn"
    t0 = w.sim_time_s
    deviations = []
    for _ in range(80):
        beh.act(w)
        assert beh.walking
        deviations.append(abs(beh.last_targets_deg["llj3"] - _gait().stand_hip_knee_deg[0]) +
                          abs(beh.last_targets_deg["rlj3"] - _gait().stand_hip_knee_deg[0]))
        w.step({})
    assert w.resets == 1
    # the first target is next to the stand pose, the amplitude grows over the ramp
    assert deviations[0] < 0.02 * max(deviations)
    assert max(deviations[:10]) < max(deviations[40:])
    assert beh.ramp == 1.0
    # after the ramp: exactly the TFS trajectory, timed from the PlayOn perception plus the lead
    beh.act(w)
    t_cycles = (w.sim_time_s - t0 + g.pd.lead_cycles * g.cycle_s) / g.cycle_s
    expected = gait_targets(g.params, t_cycles)
    for name, v in expected.items():
        assert beh.last_targets_deg[name] == pytest.approx(beh._pd.clamp_target(name, v), abs=1e-9)
    assert beh.phase_rad == pytest.approx(math.fmod(g.params.omega * t_cycles, 2 * math.pi), abs=1e-9)


def test_first_step_targets_change_smoothly_during_the_ramp() -> None:
    g = _gait(ramp_s=1.0)
    w, beh = FakeWorld(), WalkBehaviour(g)
    w.play_mode = "PlayOn"
    p = g.params
    steady_bound = p.omega * max(p.a_deg, -p.b_deg, -p.c_deg)  # largest per-cycle change when walking
    h, k = g.stand_hip_knee_deg
    span = max(abs(p.ch_deg - h) + max(p.a_deg, -p.b_deg), abs(p.ck_deg - k) - p.c_deg)  # stand -> gait
    # the first 5 cycles (targets lead by 2): u <= 0.14, smoothstep slope 6u(1-u) <= 0.73 per s, r <= 0.06
    early_bound = 0.73 * 0.02 * span + 0.06 * steady_bound + 0.05
    prev = None
    for i in range(60):
        beh.act(w)
        cur = dict(beh.last_targets_deg)
        if prev is not None:
            for j in ("llj3", "llj4", "rlj3", "rlj4"):
                assert abs(cur[j] - prev[j]) < (early_bound if i < 5 else 1.2 * steady_bound)
        prev = cur
        w.step({})


def test_walks_and_returns_to_stand_when_play_mode_leaves_play_on() -> None:
    w, beh = FakeWorld(), WalkBehaviour(_gait())
    w.play_mode = "PlayOn"
    _run(w, beh, 120)
    assert beh.walking
    w.play_mode = "BeforeKickOff"
    _run(w, beh, 100)
    assert not beh.walking
    h, k = _gait().stand_hip_knee_deg
    assert beh.last_targets_deg["llj3"] == h and beh.last_targets_deg["llj4"] == k
    assert w.joint_angles_deg["llj3"] == pytest.approx(h, abs=0.05)
    # and it can start again: a new PlayOn resets the phase and the history
    w.play_mode = "PlayOn"
    beh.act(w)
    assert beh.walking and w.resets == 2 and beh.ramp < 0.01


def test_stops_and_freezes_on_a_fall() -> None:
    w, beh = FakeWorld(), WalkBehaviour(_gait())
    w.play_mode = "PlayOn"
    _run(w, beh, 60)
    w.accel_m_s2 = ON_SIDE
    speeds = _run(w, beh, 4)
    assert not beh.fallen and any(v != 0.0 for v in speeds[-1].values())
    speeds = _run(w, beh, 2)
    assert beh.fallen and not beh.walking
    assert speeds[-1] and all(v == 0.0 for v in speeds[-1].values())
    # stays frozen even if ACC reads upright again while in PlayOn
    w.accel_m_s2 = UPRIGHT
    speeds = _run(w, beh, 10)
    assert beh.fallen and all(v == 0.0 for v in speeds[-1].values())
    # the trainer stops the trial: back to stand; the next PlayOn clears the fall
    w.play_mode = "BeforeKickOff"
    speeds = _run(w, beh, 5)
    assert any(v != 0.0 for v in speeds[0].values())
    w.play_mode = "PlayOn"
    beh.act(w)
    assert beh.walking and not beh.fallen


def test_set_gait_takes_effect_at_the_next_play_on() -> None:
    g1 = _gait()
    g2 = Gait.from_genes((5.0, -30.0, 20.0, -10.0, -35.0, 0.2), g1)
    w, beh = FakeWorld(), WalkBehaviour(g1)
    w.play_mode = "PlayOn"
    _run(w, beh, 10)
    beh.set_gait(g2)
    _run(w, beh, 10)
    assert beh.gait is g1
    w.play_mode = "BeforeKickOff"
    _run(w, beh, 3)
    assert beh.gait is g1
    w.play_mode = "PlayOn"
    _run(w, beh, 1)
    assert beh.gait is g2


def test_same_world_sequence_gives_the_same_actions() -> None:
    def trace() -> list[dict[str, float]]:
        w, beh = FakeWorld(), WalkBehaviour(_gait())
        out = _run(w, beh, 10)
        w.play_mode = "PlayOn"
        out += _run(w, beh, 200)
        return out

    assert trace() == trace()


def test_all_joints_are_commanded_within_their_speed_limits() -> None:
    w, beh = FakeWorld(robot_type=4), WalkBehaviour(_gait(), robot_type=4)
    w.play_mode = "PlayOn"
    speeds = _run(w, beh, 100)
    names = {j.perceptor: j for j in joints_for_type(4)}
    assert set(speeds[-1]) == set(names)
    for s in speeds:
        for k, v in s.items():
            assert abs(v) <= names[k].max_speed_rad_s + 1e-12


def test_arm_swing_extra_moves_each_arm_against_its_leg() -> None:
    g = _gait()
    g = dataclasses.replace(g, extras=dataclasses.replace(g.extras, arm_swing_gain=1.0), ramp_s=0.0)
    w, beh = FakeWorld(), WalkBehaviour(g)
    w.play_mode = "PlayOn"
    for _ in range(30):
        beh.act(w)
        t = beh.last_targets_deg
        assert t["laj1"] == pytest.approx(-90.0 - (t["llj3"] - g.params.ch_deg), abs=1e-9)
        assert t["raj1"] == pytest.approx(-90.0 - (t["rlj3"] - g.params.ch_deg), abs=1e-9)
        w.step({})


# ------------------------------------------------------------------ fall detector


def test_tilt_of_upright_and_lying_torso() -> None:
    assert tilt_deg(UPRIGHT) == pytest.approx(0.0)
    assert tilt_deg((0.0, 9.81, 0.0)) == pytest.approx(90.0)
    assert tilt_deg((0.0, 0.0, 0.0)) is None


def test_fall_needs_a_sustained_tilt_over_sixty_degrees() -> None:
    d = FallDetector()
    tilted_59 = (9.81 * math.sin(math.radians(59)), 0.0, 9.81 * math.cos(math.radians(59)))
    tilted_61 = (9.81 * math.sin(math.radians(61)), 0.0, 9.81 * math.cos(math.radians(61)))
    for _ in range(50):
        assert not d.update(tilted_59)
    for _ in range(4):
        assert not d.update(tilted_61)
    d.update(UPRIGHT)  # one upright reading resets the count
    for _ in range(4):
        assert not d.update(tilted_61)
    assert d.update(tilted_61)
    assert d.update(UPRIGHT)  # latched
    d.reset()
    assert not d.fallen


def test_free_fall_impacts_and_fast_spins_are_ignored() -> None:
    d = FallDetector()
    for _ in range(20):
        assert not d.update((0.1, 0.2, 0.3))  # free fall: direction meaningless
        assert not d.update((40.0, 0.0, 5.0))  # impact: several g
        assert not d.update(ON_SIDE, gyro_deg_s=(600.0, 0.0, 0.0))  # spinning fast
    # skipped readings do not reset a count in progress
    for _ in range(3):
        d.update(ON_SIDE)
    d.update((0.0, 0.0, 0.0))
    d.update(ON_SIDE)
    assert d.update(ON_SIDE)


def _heading_world(gyro_z_deg_s: float) -> FakeWorld:
    w = FakeWorld()
    w.play_mode = "PlayOn"
    w.gyro_deg_s = (0.0, 0.0, gyro_z_deg_s)
    return w


def test_the_walk_integrates_the_gyro_into_its_heading_since_play_on() -> None:
    w, beh = _heading_world(10.0), WalkBehaviour(_gait())
    _run(w, beh, 51)  # 50 intervals of 0.02 s at 10 deg/s
    assert beh.heading_deg == pytest.approx(10.0, abs=1e-6)
    # the integral of a heading growing linearly to 10 deg over 1 s (rectangle rule: 10.2 * 0.5)
    assert beh.heading_integral_deg_s == pytest.approx(5.1, abs=1e-6)


def test_heading_correction_is_off_by_default_and_makes_the_left_stride_longer_when_turned_left() -> None:
    from agent.behaviours.walk import heading_correction, walk_targets
    from agent.gait.gait_file import Extras

    g = _gait()
    assert heading_correction(g, 20.0) == 0.0
    on = dataclasses.replace(g, extras=Extras(heading_gain_per_deg=0.01, heading_max_fraction=0.3))
    assert heading_correction(on, 20.0) == pytest.approx(0.2)
    assert heading_correction(on, -50.0) == pytest.approx(-0.3)  # clipped
    pi = dataclasses.replace(g, extras=Extras(heading_gain_per_deg=0.01, heading_integral_gain_per_deg_s=0.002))
    assert heading_correction(pi, 5.0, 20.0) == pytest.approx(0.05 + 0.04)
    stand = WalkBehaviour(on).stand_pose_deg()
    posture = {n: v for n, v in stand.items() if n not in ("llj3", "llj4", "llj5", "rlj3", "rlj4", "rlj5")}
    ch = on.params.ch_deg
    for phase in (0.3, 1.5, 2.5, 4.0, 5.5):
        base, _, _ = walk_targets(on, 2.0, phase, stand, dict(posture))
        turned, _, _ = walk_targets(on, 2.0, phase, stand, dict(posture), 0.2)
        for hip, ankle, u in (("llj3", "llj5", 0.2), ("rlj3", "rlj5", -0.2)):
            assert turned[hip] - ch == pytest.approx((1 + u) * (base[hip] - ch))
            # the sole stays parallel: hip + knee + ankle unchanged
            assert turned[hip] + turned[ankle] == pytest.approx(base[hip] + base[ankle])


def test_a_heading_correction_gait_round_trips_through_yaml_and_refuses_a_bad_limit() -> None:
    from agent.gait.gait_file import Extras, GaitFileError, gait_to_dict, loads_gait

    on = dataclasses.replace(_gait(), extras=Extras(heading_gain_per_deg=0.015, heading_max_fraction=0.25))
    back = loads_gait(yaml.safe_dump(gait_to_dict(on)))
    assert back.extras == on.extras
    bad = gait_to_dict(on)
    bad["extras"]["heading_max_fraction"] = 1.5
    with pytest.raises(GaitFileError, match="heading_max_fraction"):
        loads_gait(yaml.safe_dump(bad))


def test_retune_while_walking_keeps_the_phase_and_changes_the_shape() -> None:
    gait = _gait()
    params = gait.params
    faster = gait.with_params(dataclasses.replace(params, omega=params.omega * 2.0, ch_deg=params.ch_deg + 5))
    w, beh = FakeWorld(), WalkBehaviour(gait)
    w.play_mode = "PlayOn"
    _run(w, beh, 60)
    same = WalkBehaviour(gait)
    w2 = FakeWorld()
    w2.play_mode = "PlayOn"
    _run(w2, same, 60)
    phase_before = beh.phase_rad
    beh.retune(faster, w)
    beh.act(w)
    same.act(w2)
    assert beh.walking and beh.gait is faster
    # the answer to the same perception: the old gait's phase one cycle on, the new gait's shape
    assert beh.phase_rad == pytest.approx(same.phase_rad, abs=1e-12)
    assert beh.phase_rad != phase_before
    assert beh.last_targets_deg["llj3"] != pytest.approx(same.last_targets_deg["llj3"])
    w.step({}), w2.step({})
    beh.act(w), same.act(w2)
    step = (beh.phase_rad - same.phase_rad) % (2 * math.pi)
    assert step == pytest.approx(gait.omega_rad_s * DT, rel=1e-9)  # twice as fast: one extra cycle's phase


def test_retune_before_play_on_is_set_gait() -> None:
    gait = _gait()
    other = gait.with_params(dataclasses.replace(gait.params, a_deg=gait.params.a_deg + 5))
    w, beh = FakeWorld(), WalkBehaviour(gait)
    beh.retune(other, w)
    w.play_mode = "PlayOn"
    beh.act(w)
    assert beh.walking and beh.gait is other


def test_the_gait_clock_steps_one_cycle_per_perception_on_the_real_servers_uneven_clock() -> None:
    """A walk started at 80.00 s on rcssserver3d reads 101.36, 101.38, 101.39 (a printed step of
    0.01, the 32-bit clock) 21 s in; the gait phase still advances by exactly omega each cycle.
    (Timed by ``round((t - t0) / 0.02)`` it stalled and skipped a cycle in turn from there on,
    which shook the robot until it fell, 20-40 s into the first trial on a new server.)"""
    from server_stub.rules.clock import ServerClock

    g = _gait()
    clock = ServerClock()
    for _ in range(4000):
        clock.advance()
    w, beh = FakeWorld(), WalkBehaviour(g)
    w.sim_time_s = round(clock.now_s, 2)
    w.play_mode = "PlayOn"
    phases, printed = [], []
    for _ in range(1100):
        beh.act(w)
        phases.append(beh.phase_rad)
        printed.append(w.sim_time_s)
        w.step({})
        w.sim_time_s = round(clock.advance(), 2)  # what the server prints, not 80 + k * 0.02
    assert 0.01 in {round(b - a, 2) for a, b in zip(printed, printed[1:], strict=False)}
    steps = [(b - a) % (2 * math.pi) for a, b in zip(phases, phases[1:], strict=False)]
    assert steps == pytest.approx([g.omega_rad_s * DT] * len(steps), rel=1e-9)
