"""The NAO's ``See`` perceptor: rcssserver3d 0.7.3 RestrictedVisionPerceptor as configured for the NAO.

docs/server-facts.md §3.4. Everything is seen from the **head** body part (world pose from
``NaoWorld.body_poses(rid)['head']``); head frame: x = right, y = forward, z = up.

* ``pol d h v``: d = distance from the head centre (m); h = horizontal angle (deg) in the head's
  x-y plane, 0 = straight ahead (+y), positive = to the left; v = angle above the head's x-y
  plane (deg). Reported only if |h| <= 60, |v| <= 60 and d > 0.1 (120 deg x 120 deg view cones).
* Objects: flags F1L/F2L/F1R/F2R, goal-post tops G1L/G2L/G1R/G2R, ball B, players P (team name,
  unum, body parts head/rlowerarm/llowerarm/rfoot/lfoot, each only if in view; the agent's own
  parts included: the self-exclusion is disabled upstream), and the 21 field lines L clipped to
  the view frustum (the four planes of the view cones), each endpoint as ``pol``.
* Noise (switchable): d += N(0, 0.0965) * d / 100, h += N(0, 0.1480), v += N(0, 0.1225) per
  value, plus a calibration error uniform in +-0.005 m per axis drawn once per perceptor (here:
  once per agent) and added to head-frame positions before they become polar (U0.7.3).
* Text: ``(See (F1L (pol 14.73 -9.04 3.00)) ... (B (pol ...)) (P (team T) (id 1) (head (pol ...)))
  (L (pol ...) (pol ...)))``, floats with 2 decimals, one space between sub-lists: written by
  :func:`agent.protocol.perception_text.format_see` from what this module finds in view.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np

from agent import field
from agent.protocol.perception_text import format_see
from server_stub.world_protocol import World

__all__ = [
    "BALL_NAME",
    "CALIBRATION_ERROR_M",
    "FIELD_LINES_M",
    "LANDMARKS_M",
    "MIN_DISTANCE_M",
    "NOISE_SIGMA",
    "PLAYER_PARTS",
    "VIEW_HALF_ANGLE_DEG",
    "VisionSensor",
    "VisionServer",
    "clip_segments",
    "polar_deg",
    "see_text",
]

#: Half of the 120 deg horizontal and vertical view cones.
VIEW_HALF_ANGLE_DEG = 60.0
#: Objects closer than this to the head are not reported.
MIN_DISTANCE_M = 0.1
#: Noise sigmas: distance (percent of the distance), horizontal and vertical angle (deg).
NOISE_SIGMA = (0.0965, 0.1480, 0.1225)
#: Half width of the uniform calibration error per axis, m.
CALIBRATION_ERROR_M = 0.005
BALL_NAME = "B"
#: Body parts of another robot that can be seen, in the order they are reported.
PLAYER_PARTS = ("head", "rlowerarm", "llowerarm", "rfoot", "lfoot")

#: Flags and goal-post tops, world frame (m). Names are absolute (no team flip).
LANDMARKS_M: dict[str, tuple[float, float, float]] = {**field.CORNER_FLAGS_M, **field.GOAL_FLAGS_M}
_LANDMARK_NAMES = tuple(LANDMARKS_M)
_LANDMARK_POS = np.array(list(LANDMARKS_M.values()))


def _field_lines() -> np.ndarray:
    """The 21 line segments (world, z = 0): centre line, goal lines, touch lines, penalty areas, circle."""
    hl, hw = field.FIELD_HALF_LENGTH_M, field.FIELD_HALF_WIDTH_M
    pd, phw = field.PENALTY_LENGTH_M, field.PENALTY_AREA_HALF_WIDTH_M  # penalty area depth, half width
    segs = [
        ((0, -hw), (0, hw)),  # centre line
        ((-hl, -hw), (-hl, hw)), ((hl, -hw), (hl, hw)),  # goal lines
        ((-hl, hw), (hl, hw)), ((-hl, -hw), (hl, -hw)),  # touch lines
        ((-hl, phw), (-hl + pd, phw)), ((-hl, -phw), (-hl + pd, -phw)), ((-hl + pd, -phw), (-hl + pd, phw)),
        ((hl, phw), (hl - pd, phw)), ((hl, -phw), (hl - pd, -phw)), ((hl - pd, -phw), (hl - pd, phw)),
    ]
    radius, n = field.CENTRE_CIRCLE_RADIUS_M, 10
    for k in range(n):
        a0, a1 = 2 * math.pi * k / n, 2 * math.pi * (k + 1) / n
        segs.append(((radius * math.cos(a0), radius * math.sin(a0)), (radius * math.cos(a1), radius * math.sin(a1))))
    return np.array([[[x0, y0, 0.0], [x1, y1, 0.0]] for (x0, y0), (x1, y1) in segs], dtype=float)


#: (21, 2, 3) world endpoints of the field lines.
FIELD_LINES_M = _field_lines()
_STATIC_POINTS = np.concatenate([_LANDMARK_POS, FIELD_LINES_M.reshape(-1, 3)])

_C = math.cos(math.radians(VIEW_HALF_ANGLE_DEG))
_S = math.sin(math.radians(VIEW_HALF_ANGLE_DEG))
#: Inward normals of the four planes bounding the view frustum (head frame, through the origin).
_FRUSTUM_NORMALS = np.array([[_C, _S, 0.0], [-_C, _S, 0.0], [0.0, _S, -_C], [0.0, _S, _C]])


def polar_deg(local_m: np.ndarray) -> np.ndarray:
    """(N, 3) head-frame positions -> (N, 3) (distance m, horizontal deg (left +), vertical deg (up +))."""
    x, y, z = local_m[:, 0], local_m[:, 1], local_m[:, 2]
    out = np.empty_like(local_m)
    out[:, 0] = np.sqrt(x * x + y * y + z * z)
    out[:, 1] = np.degrees(np.arctan2(-x, y))
    out[:, 2] = np.degrees(np.arctan2(z, np.hypot(x, y)))
    return out


def clip_segments(seg_local_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Clip (N, 2, 3) head-frame segments to the view frustum.

    Returns (mask of visible segments (N,), (M, 2, 3) clipped endpoints of the visible ones).
    """
    n = len(seg_local_m)
    dist = (seg_local_m.reshape(-1, 3) @ _FRUSTUM_NORMALS.T).reshape(n, 2, 4)  # >= 0 inside
    da, db = dist.transpose(1, 0, 2).copy()  # contiguous (n, 4) each: small ufuncs are much faster so
    a_out, b_out = da < 0, db < 0
    with np.errstate(divide="ignore", invalid="ignore"):
        t_cross = da / (da - db)  # only used where exactly one endpoint is outside (denominator != 0)
    # entry parameter per plane; 2 (> any exit parameter) where both ends are outside that plane
    t_in = np.where(a_out > b_out, t_cross, (a_out & b_out) * 2.0).T.copy()
    t_out = np.where(b_out > a_out, t_cross, 1.0).T.copy()
    t = np.empty((n, 2))
    np.maximum(np.maximum(t_in[0], t_in[1]), np.maximum(t_in[2], t_in[3]), out=t[:, 0])
    np.minimum(np.minimum(t_out[0], t_out[1]), np.minimum(t_out[2], t_out[3]), out=t[:, 1])
    visible = t[:, 0] <= t[:, 1]
    a = seg_local_m[:, 0, :]
    d = seg_local_m[:, 1, :] - a
    clipped = (a[:, None, :] + t[:, :, None] * d[:, None, :])[visible]
    return visible, clipped


def _in_view(pol: np.ndarray) -> np.ndarray:
    return (pol[:, 0] > MIN_DISTANCE_M) & (np.abs(pol[:, 1]) <= VIEW_HALF_ANGLE_DEG) & (
        np.abs(pol[:, 2]) <= VIEW_HALF_ANGLE_DEG)


def _add_noise(pol: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    noise = rng.normal(0.0, 1.0, size=pol.shape) * _NOISE_SIGMA
    d_noise = noise[:, 0]
    d_noise *= pol[:, 0]
    d_noise /= 100.0  # distance noise in percent of the distance
    return pol + noise


_NOISE_SIGMA = np.asarray(NOISE_SIGMA)
#: each landmark then the ball, in report order
_POINT_NAMES = (*_LANDMARK_NAMES, BALL_NAME)


def see_text(head_pose: np.ndarray, ball_pos_m: np.ndarray,
             players: list[tuple[str, int, dict[str, np.ndarray]]],
             calibration_m: np.ndarray | None = None, rng: np.random.Generator | None = None) -> str:
    """The ``(See ...)`` text seen from ``head_pose`` (4x4 world pose of the head).

    ``players``: (team name, unum, {part: 4x4 world pose}) of every robot that can be seen
    (including the viewer itself). ``calibration_m``: head-frame offset added to every position;
    ``rng``: noise source, None = no noise.
    """
    seen_players = []
    part_pos = []
    for team, unum, poses in players:
        parts = [part for part in PLAYER_PARTS if part in poses]
        seen_players.append((team, unum, parts))
        part_pos.extend(poses[part][:3, 3] for part in parts)
    return _see(np.asarray(head_pose, dtype=float), ball_pos_m, seen_players,
                np.asarray(part_pos) if part_pos else None, calibration_m, rng)


def _see(head_pose: np.ndarray, ball_pos_m: np.ndarray, players: list[tuple[str, int, list[str]]],
         part_pos_m: np.ndarray | None, calibration_m: np.ndarray | None, rng: np.random.Generator | None) -> str:
    """``see_text`` with the players given as (team, unum, part names) and their (K, 3) world positions in order."""
    rot = head_pose[:3, :3]
    origin = head_pose[:3, 3]
    offset = _ZERO3 if calibration_m is None else np.asarray(calibration_m, dtype=float)

    # One transform for everything: landmarks, line endpoints, ball, players' parts.
    world_pts = [_STATIC_POINTS, np.asarray(ball_pos_m, dtype=float)[None, :3]]
    if part_pos_m is not None:
        world_pts.append(part_pos_m)
    local = (np.concatenate(world_pts) - origin) @ rot + offset
    n_land = len(_LANDMARK_NAMES)
    n_static = len(_STATIC_POINTS)
    _, clipped = clip_segments(local[n_land:n_static].reshape(-1, 2, 3))
    n_points = len(local) - (n_static - n_land)
    pts = np.concatenate([local[:n_land], local[n_static:], clipped.reshape(-1, 3)])
    pol_all = polar_deg(pts)
    visible = _in_view(pol_all[:n_points])
    if rng is not None:
        pol_all = _add_noise(pol_all, rng)

    # What is reported, in report order, and the rows of its numbers; then the text in one go.
    vis = visible.tolist()
    objects = [name for name, v in zip(_POINT_NAMES, vis, strict=False) if v]
    rows = [i for i in range(n_land + 1) if vis[i]]
    seen_players: list[tuple[str, int, list[str]]] = []
    k = n_land + 1
    for team, unum, parts in players:
        seen: list[str] = []
        for part in parts:
            if vis[k]:
                seen.append(part)
                rows.append(k)
            k += 1
        if seen:
            seen_players.append((team, unum, seen))
    n_lines = len(clipped)
    values = pol_all[rows].ravel().tolist()
    if n_lines:
        values += pol_all[n_points:].ravel().tolist()
    return format_see(objects, seen_players, n_lines, values)


_ZERO3 = np.zeros(3)


class VisionServer(Protocol):
    """What vision reads of the server: its agents (``robot_id``, ``killed``, ``unum``, ``team_name``,
    ``agent_id``), the cycle and the structure version (the key of the per-cycle players cache)."""

    agents: Sequence[Any]
    cycle: int
    structure_version: int


class VisionSensor:
    """``See`` for the agents of one server; one calibration error per agent, drawn on first use."""

    def __init__(self, world: World, rng: np.random.Generator, noise: bool = True) -> None:
        self._world = world
        self._rng = rng
        self.noise = noise
        self._calibration: dict[int, np.ndarray] = {}
        self._rows: dict[tuple[str, ...], tuple[list[str], np.ndarray, int]] = {}
        self._players_key: tuple[Any, ...] | None = None
        self._players_value: tuple[list[tuple[str, int, list[str]]], np.ndarray | None] | None = None

    def calibration_m(self, agent_id: int) -> np.ndarray:
        """The agent's calibration error (head frame, m); zero when noise is off."""
        if not self.noise:
            return np.zeros(3)
        cal = self._calibration.get(agent_id)
        if cal is None:
            cal = self._rng.uniform(-CALIBRATION_ERROR_M, CALIBRATION_ERROR_M, size=3)
            self._calibration[agent_id] = cal
        return cal

    def see(self, server: VisionServer, rec: Any) -> str:
        """The ``(See ...)`` text for agent ``rec`` of ``server``; '' if it has no robot."""
        if rec.robot_id is None or rec.killed:
            return ""
        world = self._world
        own = world.body_pose_array(rec.robot_id)
        players, positions = self._players(server, world)
        head = own[self._part_rows(world, rec.robot_id)[2]]
        return _see(head, world.ball_pos_m, players, positions,
                    self.calibration_m(rec.agent_id), self._rng if self.noise else None)

    def _players(self, server: VisionServer,
                 world: World) -> tuple[list[tuple[str, int, list[str]]], np.ndarray | None]:
        """(team, unum, seen part names) of every player and their parts' world positions, in order.

        The same for every viewer of one cycle: kept for the cycle (keyed by the server's cycle and
        structure version), so a full game costs one pass per cycle instead of one per viewer.
        """
        key = (server.cycle, server.structure_version, len(server.agents))
        if self._players_key == key and self._players_value is not None:
            return self._players_value
        players: list[tuple[str, int, list[str]]] = []
        positions = []
        for other in server.agents:
            if other.robot_id is None or other.killed or other.unum is None or not other.team_name:
                continue
            parts, rows, _ = self._part_rows(world, other.robot_id)
            players.append((other.team_name, int(other.unum), parts))
            positions.append(world.body_pose_array(other.robot_id)[rows, :3, 3])
        value = (players, np.concatenate(positions) if positions else None)
        self._players_key, self._players_value = key, value
        return value

    def _part_rows(self, world: World, rid: int) -> tuple[list[str], np.ndarray, int]:
        """(seen parts present on the robot, their rows in ``body_pose_array``, the head's row)."""
        names = tuple(world.body_part_names(rid))
        entry = self._rows.get(names)
        if entry is None:
            index = {n: i for i, n in enumerate(names)}
            parts = [p for p in PLAYER_PARTS if p in index]
            entry = (parts, np.array([index[p] for p in parts], dtype=np.intp), index["head"])
            self._rows[names] = entry
        return entry
