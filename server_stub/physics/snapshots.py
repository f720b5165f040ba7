"""Exact snapshots of a :class:`~server_stub.physics.world.NaoWorld` (``save_state`` / ``restore_state``).

A snapshot is an ``.npz`` blob: MuJoCo's integration state (``mj_getState``), the motor
commands in force and pending, each robot's accelerometer memory and auto-disable state, the
cycle count, whether the ball is in play (``ball.py``) and the robot layout (id, type, collision
slot), which must match on restore.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from server_stub.physics.contacts import FootForces
from server_stub.physics.robot import RobotRecord

__all__ = ["STATE_SPEC", "Snapshot", "decode_snapshot", "encode_snapshot", "robot_layout"]

#: The MuJoCo state a snapshot holds.
STATE_SPEC = mujoco.mjtState.mjSTATE_INTEGRATION
_FOOT_KEYS = ("lf", "rf", "lf1", "rf1")
_ARRAYS = ("mj", "cmd", "pending", "vprev", "acc", "cycle", "layout", "sleep", "sleep_feet")


def robot_layout(robots: Sequence[RobotRecord]) -> np.ndarray:
    """(n, 3) (robot id, type, collision slot) of the robots, in order."""
    return np.array([(r.rid, r.robot_type, r.slot) for r in robots], dtype=np.int64).reshape(-1, 3)


def encode_snapshot(m: mujoco.MjModel, d: mujoco.MjData, robots: Sequence[RobotRecord], cmd: np.ndarray,
                    pending: np.ndarray, cycle: int, ball_in_play: bool = False) -> bytes:
    """The snapshot blob of the world's current state."""
    mj = np.empty(mujoco.mj_stateSize(m, STATE_SPEC))
    mujoco.mj_getState(m, d, mj, STATE_SPEC)
    buf = io.BytesIO()
    np.savez(
        buf,
        mj=mj,
        cmd=cmd,
        pending=pending,
        vprev=np.array([r.v_prev for r in robots]).reshape(-1, 3),
        acc=np.array([r.acc for r in robots]).reshape(-1, 3),
        cycle=np.array([cycle], dtype=np.int64),
        layout=robot_layout(robots),
        sleep=np.array([(int(r.asleep), r.idle_cycles) for r in robots], dtype=np.int64).reshape(-1, 2),
        sleep_feet=np.array([_pack_feet(r) for r in robots]).reshape(-1, 4, 8),
        ball=np.array([int(ball_in_play)], dtype=np.int64),
    )
    return buf.getvalue()


@dataclass
class Snapshot:
    """A decoded snapshot, checked against the world it is restored into."""

    arrays: dict[str, np.ndarray]

    @property
    def ball_in_play(self) -> bool:
        """The ball had its in-play physics (False in snapshots made before it was recorded)."""
        ball = self.arrays.get("ball")
        return bool(ball[0]) if ball is not None else False

    def apply_to_robots(self, robots: Sequence[RobotRecord]) -> None:
        """Each robot's accelerometer memory and auto-disable state from the snapshot."""
        arrays = self.arrays
        for k, r in enumerate(robots):
            r.v_prev = arrays["vprev"][k].copy()
            r.acc = arrays["acc"][k].copy()
            r.asleep, r.idle_cycles = bool(arrays["sleep"][k][0]), int(arrays["sleep"][k][1])
            r.sleep_feet = _unpack_feet(arrays["sleep_feet"][k])


def decode_snapshot(state: bytes, m: mujoco.MjModel, robots: Sequence[RobotRecord],
                    cmd_shape: tuple[int, ...]) -> Snapshot:
    """Read a blob of :func:`encode_snapshot`; ``ValueError`` unless it belongs to this world."""
    try:
        with np.load(io.BytesIO(state), allow_pickle=False) as z:
            arrays = {k: z[k] for k in _ARRAYS}
            if "ball" in z.files:
                arrays["ball"] = z["ball"]
    except (OSError, ValueError, KeyError, EOFError) as exc:
        raise ValueError(f"not a NaoWorld state: {exc}") from exc
    if not np.array_equal(arrays["layout"], robot_layout(robots)):
        raise ValueError("state belongs to a world with different robots")
    if arrays["mj"].shape != (mujoco.mj_stateSize(m, STATE_SPEC),) or arrays["cmd"].shape != cmd_shape:
        raise ValueError("state does not match this world's model")
    return Snapshot(arrays)


def _pack_feet(r: RobotRecord) -> np.ndarray:
    """``RobotRecord.sleep_feet`` as a (4, 8) array: per foot key (present, has-data, centre xyz, force xyz)."""
    out = np.zeros((4, 8))
    if r.sleep_feet is not None:
        out[:, 1] = 1.0
        for k, key in enumerate(_FOOT_KEYS):
            if key in r.sleep_feet:
                centre, force = r.sleep_feet[key]
                out[k, 0] = 1.0
                out[k, 2:5] = centre
                out[k, 5:8] = force
    return out


def _unpack_feet(packed: np.ndarray) -> FootForces | None:
    if not packed[:, 1].any():
        return None
    return {key: (packed[k, 2:5].copy(), packed[k, 5:8].copy()) for k, key in enumerate(_FOOT_KEYS) if packed[k, 0]}
