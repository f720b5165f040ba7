"""Throughput of the Gymnasium env (trainer/extras/gym_env.py): env steps/s and sim seconds per wall second.

Run: ``python bench/bench_gym.py [--seconds 20]``. Prints one line per action mode, plus the
share of a cycle spent building the perception (the protocol's 2-decimal numbers, the price of
observations that equal the agent's) and the cost of a reset. Needs ``tfswalk[gym]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from agent.gait.gait_file import load_gait, starter_gait_path
from trainer.engines.inprocess import perception_of
from trainer.extras.gym_env import NaoWalkEnv


def _run(env: NaoWalkEnv, action_fn, sim_s: float) -> tuple[int, float, float]:
    """(env steps, sim seconds, wall seconds) over about ``sim_s`` of sim time, resetting at episode ends."""
    env.reset(seed=0)
    steps, sim, t0 = 0, 0.0, time.perf_counter()
    while sim < sim_s:
        _, _, term, trunc, info = env.step(action_fn())
        steps += 1
        if term or trunc:
            sim += info["sim_time_s"]
            env.reset(seed=steps)
    sim += env.elapsed_s if not (term or trunc) else 0.0
    return steps, sim, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=float, default=20.0, help="sim seconds per mode")
    args = ap.parse_args()
    rng = np.random.default_rng(0)

    env = NaoWalkEnv(action_mode="joint_velocity", max_episode_s=10.0)
    small = env.action_space.high * 0.05
    steps, sim, wall = _run(env, lambda: (small * rng.uniform(-1, 1, size=small.shape)).astype(np.float32),
                            args.seconds)
    joint_step_s = wall / steps
    print(f"joint_velocity: {steps / wall:8.1f} env steps/s  {sim / wall:6.1f} sim s per wall s  "
          f"({steps} steps, {sim:.1f} sim s, {wall:.2f} wall s)")

    g = load_gait(starter_gait_path())
    genes = np.array([*g.genes[:5], g.omega_rad_per_cycle], dtype=np.float32)
    env_t = NaoWalkEnv(action_mode="tfs", max_episode_s=10.0, tfs_step_s=1.0)
    steps, sim, wall = _run(env_t, lambda: genes, args.seconds)
    print(f"tfs (1 s/step):  {steps / wall:8.1f} env steps/s  {sim / wall:6.1f} sim s per wall s  "
          f"({steps} steps, {sim:.1f} sim s, {wall:.2f} wall s)")

    env.reset(seed=0)
    loop = env.loop
    n = 2000
    t0 = time.perf_counter()
    for _ in range(n):
        perception_of(loop.world, loop.robot_id, loop.joint_names, 1.0, 1.0, "PlayOn")
    per = (time.perf_counter() - t0) / n
    t0 = time.perf_counter()
    for _ in range(50):
        env.reset(seed=0)
    reset = (time.perf_counter() - t0) / 50
    print(f"perception: {per * 1e6:.0f} us per cycle ({per / joint_step_s * 100:.0f}% of a joint_velocity step); "
          f"reset (stand reset and settle): {reset * 1e3:.2f} ms")


if __name__ == "__main__":
    main()
