"""Trials on real stub servers: placement, fitness, independence and reproducibility.

Each test starts its own stub subprocess(es) on checked-free loopback ports.
"""

from __future__ import annotations

import pytest

from agent.gait.gait_file import gait_to_dict, load_gait
from server_stub.config import StubSettings
from trainer.engines.session import TrialSession
from trainer.trials.trial_spec import PAPER_TRIAL, RUN_TRIAL
from trainer.workers.worker import WorkerSpec

STARTER = load_gait("gaits/starter.yaml")
WILD = (0.0, -10.0, 40.0, -40.0, -30.0, 0.9)  # falls within a second or two


def _spec(duration_s: float, trial=PAPER_TRIAL) -> WorkerSpec:
    return WorkerSpec(trial=trial.with_duration(duration_s), gait_template=gait_to_dict(STARTER),
                      stub=StubSettings(vision=True))


@pytest.fixture(scope="module")
def session():
    s = TrialSession(_spec(3.0))
    yield s
    s.close()


def test_starter_gait_walks_forward_along_the_trial_heading(session: TrialSession) -> None:
    r = session.evaluate(STARTER.genes)
    assert not r.fell
    assert r.sim_time_s == pytest.approx(3.0, abs=0.05)
    assert r.distance_m > 0.3
    assert r.fitness == pytest.approx(r.distance_m - 0.5 * abs(r.deviation_m))


def test_a_wild_gait_falls_and_the_trial_ends_at_the_fall(session: TrialSession) -> None:
    r = session.evaluate(WILD)
    assert r.fell and r.end_reason == "fell"
    assert r.fall_time_s is not None and r.fall_time_s < 3.0


def test_a_trial_does_not_depend_on_the_trials_before_it(session: TrialSession) -> None:
    first = session.evaluate(STARTER.genes)
    session.evaluate(WILD)
    session.evaluate((15.0, -35.0, 21.0, -7.0, -35.0, 0.43))
    again = session.evaluate(STARTER.genes)
    assert again.as_dict() | {"wall_time_s": 0} == first.as_dict() | {"wall_time_s": 0}


def test_the_same_gait_gives_the_same_fitness_on_another_stub(session: TrialSession) -> None:
    other = TrialSession(_spec(3.0))
    try:
        jitter = (0.003, -0.002, 0.3)
        assert other.evaluate(STARTER.genes, jitter).fitness == session.evaluate(STARTER.genes, jitter).fitness
    finally:
        other.close()


def test_a_fraction_of_a_degree_of_start_jitter_is_a_different_trial(session: TrialSession) -> None:
    base = session.evaluate(STARTER.genes)
    turned = session.evaluate(STARTER.genes, (0.0, 0.0, 0.3))
    assert turned.fitness != base.fitness  # chaotic but deterministic


def test_a_pure_shift_of_the_start_is_a_symmetry_of_the_stub(session: TrialSession) -> None:
    # Unlike ODE on the real server (where 4 mm changed a walk's outcome), MuJoCo on a flat
    # floor gives the identical walk, shifted: position jitter alone tests nothing here.
    base = session.evaluate(STARTER.genes)
    shifted = session.evaluate(STARTER.genes, (0.004, 0.0, 0.0))
    assert shifted.fitness == pytest.approx(base.fitness, abs=1e-9)


def test_a_server_that_dies_is_restarted_and_the_trial_rerun() -> None:
    s = TrialSession(_spec(1.0))
    try:
        before = s.evaluate(STARTER.genes)
        s._stub.stop()  # the server dies between trials
        with pytest.raises((ConnectionError, TimeoutError, OSError)):
            s.evaluate(STARTER.genes)
        s.restart()
        assert s.evaluate(STARTER.genes).fitness == before.fitness
    finally:
        s.close()


def test_the_run_challenge_trial_scores_speed_from_the_start_line() -> None:
    s = TrialSession(_spec(3.0, RUN_TRIAL))
    try:
        r = s.evaluate(STARTER.genes)
    finally:
        s.close()
    assert not r.fell
    assert r.distance_m > 0.3


def test_the_run_challenge_counts_feet_off_the_ground_over_every_perception_of_the_run(monkeypatch) -> None:
    """One FRP sample per agent cycle up to the last judged frame, however monitor frames interleave."""
    import trainer.trials.judges as judges_module

    counted: list[int] = []
    real = judges_module.feet_off_ground_fraction

    def spy(feet):  # type: ignore[no-untyped-def]
        feet = list(feet)
        counted.append(len(feet))
        return real(feet)

    monkeypatch.setattr(judges_module, "feet_off_ground_fraction", spy)
    s = TrialSession(_spec(2.0, RUN_TRIAL))
    try:
        first = s.evaluate(STARTER.genes)
        second = s.evaluate(STARTER.genes)
    finally:
        s.close()
    assert first.fitness == second.fitness
    assert counted == [round(first.sim_time_s / 0.02)] * 2


def _served_stub(*args: str):
    from server_stub.launcher import StubProcess

    return StubProcess.start(extra_args=("--no-vision-noise", *args))


def test_the_real_server_path_places_checks_and_walks_on_a_server_given_by_address() -> None:
    from trainer.workers.worker import ServerAddress

    with _served_stub() as stub:  # used as if it were an rcssserver3d: move + settle, no extensions
        spec = WorkerSpec(trial=PAPER_TRIAL.with_duration(1.0), gait_template=gait_to_dict(STARTER),
                          server=ServerAddress(stub.host, stub.agent_port, stub.monitor_port))
        s = TrialSession(spec)
        try:
            r = s.evaluate(STARTER.genes)
        finally:
            s.close()
    assert not r.fell and r.distance_m > 0.05


def test_a_server_in_real_time_mode_is_refused_with_the_setting_to_change() -> None:
    from trainer.engines.session import ServerSettingsError
    from trainer.workers.worker import ServerAddress

    with _served_stub("--realtime") as stub:
        spec = WorkerSpec(trial=PAPER_TRIAL.with_duration(1.0), gait_template=gait_to_dict(STARTER),
                          server=ServerAddress(stub.host, stub.agent_port, stub.monitor_port))
        s = TrialSession(spec)
        try:
            with pytest.raises(ServerSettingsError, match="enableRealTimeMode"):
                s.evaluate(STARTER.genes)
        finally:
            s.close()


def test_a_placement_counts_any_frame_since_the_move_that_shows_the_robot_upright_at_the_spot() -> None:
    """The real monitor stream comes in bursts: the frame that showed the robot placed may be followed,
    in the same burst, by one where its stand pose has already toppled it."""
    import numpy as np

    from agent.protocol.scene_graph.snapshot import AgentPose, MonitorSnapshot

    def snap(i: int, xy: tuple[float, float], yaw: float, up_z: float) -> MonitorSnapshot:
        pose = AgentPose("Left", 1, 0, (*xy, 0.35), yaw, (0.0, (1 - up_z ** 2) ** 0.5, up_z), np.eye(4))
        return MonitorSnapshot(i, 0.0, "BeforeKickOff", None, {("Left", 1): pose})

    class Burst:
        def __init__(self, snaps: list[MonitorSnapshot]) -> None:
            self.snaps = snaps

        def pop_snapshots(self) -> list[MonitorSnapshot]:
            out, self.snaps = self.snaps, []
            return out

    spec = WorkerSpec(trial=PAPER_TRIAL, gait_template=gait_to_dict(STARTER), server=None)
    s = TrialSession(spec)
    s._team, s._unum = "Left", 1
    placed, toppled = snap(0, (-21.0, -21.0), 45.0, 1.0), snap(1, (-20.9, -21.05), 80.0, 0.2)
    s._monitor = Burst([placed, toppled])  # type: ignore[assignment]
    assert s._placed_since_move(-21.0, -21.0, 45.0)
    s._monitor = Burst([toppled])  # type: ignore[assignment]
    assert not s._placed_since_move(-21.0, -21.0, 45.0)
    lying_at_spot = snap(2, (-21.0, -21.0), 45.0, 0.1)  # fallen where it was placed: not placed
    s._monitor = Burst([lying_at_spot])  # type: ignore[assignment]
    assert not s._placed_since_move(-21.0, -21.0, 45.0)


class _SettleScript:
    """Stands in for a real server's placement and settle: the settled robot is down ``downs`` times."""

    def __init__(self, session: TrialSession, downs: int) -> None:
        import numpy as np

        from agent.protocol.scene_graph.snapshot import AgentPose

        self.placements = 0
        self.downs = downs
        up = AgentPose("Left", 1, 0, (-21.0, -21.0, 0.38), 45.0, (0.0, 0.0, 1.0), np.eye(4))
        down = AgentPose("Left", 1, 0, (-21.2, -21.1, 0.05), 45.0, (0.7, 0.7, 0.1), np.eye(4))
        session._place = self.place  # type: ignore[method-assign]
        session._settle = lambda: None  # type: ignore[method-assign]
        session._pose = lambda: down if self.placements <= self.downs else up  # type: ignore[method-assign]

    def place(self, x_m: float, y_m: float, heading_deg: float, attempts: int = 3) -> None:
        self.placements += 1


@pytest.mark.parametrize(("downs", "placements"), [(0, 1), (1, 2), (2, 3), (5, 3)])
def test_a_real_server_robot_down_after_its_settle_is_placed_again(downs: int, placements: int) -> None:
    from trainer.engines.session import SETTLE_ATTEMPTS
    from trainer.workers.worker import ServerAddress

    spec = WorkerSpec(trial=PAPER_TRIAL, gait_template=gait_to_dict(STARTER),
                      server=ServerAddress("127.0.0.1", 3100, 3200))
    s = TrialSession(spec)  # nothing is connected before open()
    script = _SettleScript(s, downs)
    assert s._prepare_start((0.0, 0.0, 0.0)) == []
    # a robot that fell while it settled is placed again, up to SETTLE_ATTEMPTS placements; after
    # those the trial is walked anyway (a stand the gait cannot hold is its own result)
    assert script.placements == placements <= SETTLE_ATTEMPTS
    assert s.settle_retries == min(downs, SETTLE_ATTEMPTS)


@pytest.mark.parametrize(("fell", "fall_time_s", "down"), [(True, 0.04, True), (True, 0.2, True), (True, 0.32, False),
                                                           (False, None, False)])
def test_a_real_server_trial_that_falls_before_the_gait_could_fell_it_counts_as_a_bad_start(
        fell: bool, fall_time_s: float | None, down: bool) -> None:
    from trainer.engines.session import _down_at_start
    from trainer.trials.fitness import TrialResult

    r = TrialResult.from_dict({"fitness": 0.0, "distance_m": 0.0, "deviation_m": 0.0, "fell": fell,
                               "fall_time_s": fall_time_s, "sim_time_s": fall_time_s or 77.0})
    assert _down_at_start(r) is down
