"""The Gymnasium environment ``tfswalk/NaoWalk-v0`` (trainer/extras/gym_env.py) over the stub's physics."""

from __future__ import annotations

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from agent.behaviours.walk import WalkBehaviour  # noqa: E402
from agent.gait.gait_file import load_gait, starter_gait_path  # noqa: E402
from trainer.engines.inprocess import InProcessTrial  # noqa: E402
from trainer.extras import gym_env  # noqa: E402
from trainer.extras.gym_env import ENV_ID, NaoWalkEnv, observation_layout  # noqa: E402

STARTER = load_gait(starter_gait_path())
STARTER_GENES = np.array([*STARTER.genes[:5], STARTER.omega_rad_per_cycle], dtype=np.float32)


@pytest.fixture(scope="module")
def joint_env() -> NaoWalkEnv:
    return NaoWalkEnv(action_mode="joint_velocity", max_episode_s=3.0)


@pytest.fixture(scope="module")
def tfs_env() -> NaoWalkEnv:
    return NaoWalkEnv(action_mode="tfs", max_episode_s=6.0)


@pytest.mark.parametrize("mode", ["joint_velocity", "tfs"])
def test_gymnasium_env_checker_passes(mode: str) -> None:
    env = NaoWalkEnv(action_mode=mode, max_episode_s=2.0, tfs_step_s=0.2)
    check_env(env, skip_render_check=True)


def test_make_by_registered_id_gives_the_env() -> None:
    env = gym.make(ENV_ID, action_mode="tfs", max_episode_s=1.0)
    assert isinstance(env.unwrapped, NaoWalkEnv)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    env.close()


def test_action_spaces_follow_joint_speeds_and_table_one() -> None:
    env = NaoWalkEnv(action_mode="joint_velocity", robot_type=2)
    from agent.robot_types import joints_for_type
    vmax = [j.max_speed_rad_s for j in joints_for_type(2)]
    np.testing.assert_allclose(env.action_space.high, vmax, rtol=1e-6)
    np.testing.assert_allclose(env.action_space.low, [-v for v in vmax], rtol=1e-6)
    tfs = NaoWalkEnv(action_mode="tfs")
    np.testing.assert_allclose(tfs.action_space.low, [-10, -50, 0, -45, -40, 0.05], rtol=1e-6)
    np.testing.assert_allclose(tfs.action_space.high, [30, 0, 45, 0, 0, 1], rtol=1e-6)


def test_observation_layout_covers_the_vector_and_type4_has_toe_forces() -> None:
    lay0 = observation_layout(0)
    assert lay0["joint_angles_deg"] == slice(0, 22)
    assert max(s.stop for s in lay0.values()) == 22 * 2 + 6 + 2 * 6
    lay4 = observation_layout(4)
    assert "lf1_force_n" in lay4 and "rf1_centre_m" in lay4
    assert max(s.stop for s in lay4.values()) == 24 * 2 + 6 + 4 * 6


def test_observation_holds_the_protocols_two_decimal_numbers(joint_env: NaoWalkEnv) -> None:
    obs, _ = joint_env.reset(seed=1)
    lay = joint_env.layout
    for key in ("joint_angles_deg", "gyro_deg_s", "accel_m_s2", "lf_force_n", "rf_force_n"):
        part = obs[lay[key]].astype(np.float64)
        np.testing.assert_allclose(part * 100.0, np.round(part * 100.0), atol=1e-3)
    # standing on both feet at the start: the feet carry the weight, the accelerometer reads ~g
    assert obs[lay["lf_force_n"]][2] > 5.0 and obs[lay["rf_force_n"]][2] > 5.0
    assert obs[lay["accel_m_s2"]][2] == pytest.approx(9.81, abs=0.5)


def test_same_seed_gives_the_same_start_and_trajectory(joint_env: NaoWalkEnv) -> None:
    rng = np.random.default_rng(7)
    actions = [joint_env.action_space.high * rng.uniform(-0.3, 0.3, size=22).astype(np.float32) for _ in range(40)]

    def run() -> tuple[np.ndarray, list[np.ndarray], list[float]]:
        obs0, _ = joint_env.reset(seed=3)
        obs, rewards = [], []
        for a in actions:
            o, r, term, trunc, _ = joint_env.step(a)
            obs.append(o)
            rewards.append(r)
            if term or trunc:
                break
        return obs0, obs, rewards

    first, second = run(), run()
    np.testing.assert_array_equal(first[0], second[0])
    assert len(first[1]) == len(second[1])
    for a, b in zip(first[1], second[1], strict=True):
        np.testing.assert_array_equal(a, b)
    assert first[2] == second[2]


def test_different_seeds_jitter_the_start(joint_env: NaoWalkEnv) -> None:
    _, info3 = joint_env.reset(seed=3)
    _, info4 = joint_env.reset(seed=4)
    assert not np.array_equal(info3["torso_pos_m"], info4["torso_pos_m"])
    d = np.abs(info3["torso_pos_m"][:2] - info4["torso_pos_m"][:2])
    assert np.all(d <= 2 * joint_env.start_jitter_m + 1e-9)


def test_a_command_first_shows_in_the_observation_after_the_next(joint_env: NaoWalkEnv) -> None:
    joint_env.reset(seed=5)
    o1_zero, *_ = joint_env.step(np.zeros(22, dtype=np.float32))
    o2_zero, *_ = joint_env.step(np.zeros(22, dtype=np.float32))
    joint_env.reset(seed=5)
    o1_full, *_ = joint_env.step(joint_env.action_space.high)
    o2_full, *_ = joint_env.step(np.zeros(22, dtype=np.float32))
    np.testing.assert_array_equal(o1_zero, o1_full)  # one-cycle pipeline delay
    assert not np.array_equal(o2_zero, o2_full)


def test_driving_every_joint_at_full_speed_falls_and_terminates(joint_env: NaoWalkEnv) -> None:
    joint_env.reset(seed=0)
    for _ in range(150):
        _, _, term, trunc, info = joint_env.step(joint_env.action_space.high)
        if term or trunc:
            break
    assert term and not trunc
    assert info["up_z"] < 0.6 or info["torso_pos_m"][2] < 0.25
    with pytest.raises(RuntimeError):
        joint_env.step(np.zeros(22, dtype=np.float32))


def test_standing_still_is_truncated_at_the_time_limit() -> None:
    env = NaoWalkEnv(action_mode="tfs", max_episode_s=0.5, tfs_step_s=0.2)
    env.reset(seed=0)
    steps = 0
    # ch = ck = A = B = C = 0 and the slowest omega: nearly still legs
    still = np.array([0, 0, 0, 0, 0, 0.05], dtype=np.float32)
    while True:
        _, _, term, trunc, info = env.step(still)
        steps += 1
        if term or trunc:
            break
    assert trunc and not term
    assert steps == 3 and info["sim_time_s"] == pytest.approx(0.5)


def test_starter_genes_walk_forward_and_rewards_sum_to_the_paper_fitness(tfs_env: NaoWalkEnv) -> None:
    tfs_env.reset(seed=2)
    total = 0.0
    for _ in range(5):
        _, r, term, trunc, info = tfs_env.step(STARTER_GENES)
        total += r
        assert not term
    assert total > 0.5  # the starter walks about 0.28 m/s
    assert info["distance_m"] > 0.5
    assert total == pytest.approx(info["distance_m"] - 0.5 * abs(info["deviation_m"]), abs=1e-9)
    assert info["sim_time_s"] == pytest.approx(5.0)


def test_tfs_mode_with_constant_genes_walks_the_trainers_in_process_trial() -> None:
    env = NaoWalkEnv(action_mode="tfs", tfs_step_s=0.5, start_jitter_m=0.0, start_jitter_deg=0.0)
    env.reset(seed=0)
    walked = []
    for _ in range(4):
        *_, info = env.step(STARTER_GENES)
        walked.append(info["torso_pos_m"])
    gait = STARTER.with_params(gym_env._tfs_params(STARTER_GENES.astype(np.float64), STARTER))
    trial = InProcessTrial(STARTER, env.trial)
    trial.start(gait)
    states = list(trial.cycles(2.02))
    for k, pos in enumerate(walked, start=1):
        np.testing.assert_array_equal(pos, states[25 * k].torso_pos_m)


def test_a_gene_change_in_tfs_mode_retunes_the_walk_without_restarting_it(tfs_env: NaoWalkEnv) -> None:
    tfs_env.reset(seed=0)
    tfs_env.step(STARTER_GENES)
    behaviour = tfs_env.loop.behaviour
    faster = STARTER_GENES.copy()
    faster[5] *= 1.2
    tfs_env.step(faster)
    assert tfs_env.loop.behaviour is behaviour and behaviour.walking
    assert behaviour.gait.params.omega == pytest.approx(float(faster[5]), rel=1e-6)


def test_the_start_is_the_stubs_stand_reset_in_the_walks_stand_pose() -> None:
    env = NaoWalkEnv(start_jitter_m=0.0, start_jitter_deg=0.0)
    obs, info = env.reset(seed=0)
    stand = WalkBehaviour(STARTER, 0).stand_pose_deg()
    angles = obs[env.layout["joint_angles_deg"]]
    for name, angle in zip(env.joint_names, angles, strict=True):
        assert angle == pytest.approx(stand[name], abs=1.0), name
    assert info["distance_m"] == pytest.approx(0.0, abs=0.02) and info["sim_time_s"] == 0.0


def test_bad_arguments_are_rejected() -> None:
    with pytest.raises(ValueError):
        NaoWalkEnv(action_mode="torque")
    env = NaoWalkEnv(max_episode_s=1.0)
    with pytest.raises(RuntimeError):
        env.step(np.zeros(22, dtype=np.float32))
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.step(np.full(22, np.nan, dtype=np.float32))


def test_module_registers_the_id_once() -> None:
    gym_env._register()
    assert ENV_ID in gym.registry


def test_the_example_of_docs_gym_md_runs_and_its_starter_genes_walk() -> None:
    """The documented example, as written (its episode shortened only by the time limit it sets)."""
    import re
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[2] / "docs" / "gym.md").read_text(encoding="utf-8")
    code = re.search(r"```python\n(.*?)```", doc, re.S).group(1).replace("print(", "_ = (")
    scope: dict = {}
    exec(compile(code, "docs/gym.md", "exec"), scope)  # noqa: S102 - the repository's own example
    assert scope["info"]["distance_m"] > 5.0 and not scope["terminated"]
