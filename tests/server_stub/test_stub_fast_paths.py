# ruff: noqa: UP031  (the reference texts use C-style %.2f like the real server)
"""The stub's per-cycle fast paths give exactly what the straightforward implementations give.

Each test holds a plain reference version (one item at a time, as the code was written first)
and compares the optimised code with it on many states.
"""

from __future__ import annotations

import math
import re
import socket

import mujoco
import numpy as np
import pytest

from agent.protocol.perception_text import template_for_type
from agent.protocol.scene_graph.writer import AgentSceneInfo, SceneGraphWriter, _format_rows
from agent.robot_types import joint_by_effector, joints_for_type
from server_stub.network.agent_port import AgentConnection
from server_stub.network.agent_record import AgentRecord
from server_stub.perception.vision import (
    BALL_NAME,
    FIELD_LINES_M,
    LANDMARKS_M,
    MIN_DISTANCE_M,
    NOISE_SIGMA,
    PLAYER_PARTS,
    VIEW_HALF_ANGLE_DEG,
    clip_segments,
    see_text,
)
from server_stub.physics.world import NaoWorld


# --------------------------------------------------------------------------- foot forces
def _reference_foot_forces(w: NaoWorld, rid: int) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """FRP with ``mj_contactForce`` contact by contact and a loop per foot."""
    r = w._robots[rid]
    m, d = w.model, w.data
    sums: dict[int, list] = {}
    f6 = np.zeros(6)
    for k in range(d.ncon):
        g1, g2 = (int(g) for g in d.contact.geom[k])
        if g2 in r.foot_geoms:
            foot, sign = g2, 1.0
        elif g1 in r.foot_geoms:
            foot, sign = g1, -1.0
        else:
            continue
        mujoco.mj_contactForce(m, d, k, f6)
        f = sign * (d.contact.frame[k].reshape(3, 3).T @ f6[:3])
        mag = float(np.linalg.norm(f))
        s = sums.setdefault(foot, [np.zeros(3), np.zeros(3), 0.0])
        s[0] = s[0] + d.contact.pos[k] * mag
        s[1] = s[1] + f
        s[2] += mag
    out = {}
    for foot, (pm, f, total) in sums.items():
        if total <= 0.0:
            continue
        key, body = r.foot_geoms[foot]
        rot = d.xmat[body].reshape(3, 3)
        out[key] = (rot.T @ (pm / total - d.xpos[body]), rot.T @ f)
    return out


@pytest.mark.parametrize("robot_type", [0, 4])
def test_foot_forces_match_mj_contact_force_contact_by_contact(robot_type: int) -> None:
    w = NaoWorld()
    rid = w.add_robot(robot_type, (0.0, 0.0, 0.4), -90.0)
    names = [j.perceptor for j in joints_for_type(robot_type)]
    rng = np.random.default_rng(3)
    w.stand_reset(rid, {}, (0.0, 0.0), 0.0, settle_cycles=5)
    feet_seen = set()
    for k in range(160):
        if k % 8 == 0:
            w.set_joint_velocities(rid, {n: float(rng.normal(0.0, 2.0)) for n in names})
        w.step_cycle()
        if k % 3 == 0:
            w.body_poses(rid)  # kinematics refreshed on some cycles only, as in the server
        got, want = w.foot_forces(rid), _reference_foot_forces(w, rid)
        assert got.keys() == want.keys()
        for key in want:
            feet_seen.add(key)
            np.testing.assert_allclose(got[key][0], want[key][0], rtol=0, atol=1e-9)
            np.testing.assert_allclose(got[key][1], want[key][1], rtol=1e-12, atol=1e-9)
    assert {"lf", "rf"} <= feet_seen


def test_set_joint_velocities_clamps_ignores_nan_and_stops_at_an_unknown_name() -> None:
    w = NaoWorld()
    rid = w.add_robot(0, (0.0, 0.0, 0.4), 0.0)
    vmax = {j.perceptor: j.max_speed_rad_s for j in joints_for_type(0)}
    with pytest.raises(KeyError):
        w.set_joint_velocities(rid, {"hj1": 100.0, "hj2": math.nan, "nope": 1.0, "raj1": 1.0})
    pending = dict(zip(w.joint_names(rid), w._motors.pending.tolist(), strict=True))
    assert pending["hj1"] == vmax["hj1"]
    assert math.isnan(pending["hj2"]) and math.isnan(pending["raj1"])


# --------------------------------------------------------------------------- vision
_C, _S = math.cos(math.radians(60.0)), math.sin(math.radians(60.0))
_NORMALS = np.array([[_C, _S, 0.0], [-_C, _S, 0.0], [0.0, _S, -_C], [0.0, _S, _C]])


def _reference_clip(seg: np.ndarray) -> list[np.ndarray]:
    out = []
    for a, b in seg:
        t0, t1, ok = 0.0, 1.0, True
        for nrm in _NORMALS:
            da, db = float(a @ nrm), float(b @ nrm)
            if da < 0 and db < 0:
                ok = False
            elif da < 0:
                t0 = max(t0, da / (da - db))
            elif db < 0:
                t1 = min(t1, da / (da - db))
        if ok and t0 <= t1:
            out.append(np.array([a + t0 * (b - a), a + t1 * (b - a)]))
    return out


def _reference_polar(p: np.ndarray) -> np.ndarray:
    x, y, z = p
    return np.array([math.sqrt(x * x + y * y + z * z), math.degrees(math.atan2(-x, y)),
                     math.degrees(math.atan2(z, math.hypot(x, y)))])


def _reference_see(head: np.ndarray, ball: np.ndarray, players: list, cal: np.ndarray | None,
                   rng: np.random.Generator | None) -> list[tuple[str, list[float]]]:
    """(item kind, numbers) of the See text, object by object (noise drawn in the same order)."""
    rot, origin = head[:3, :3], head[:3, 3]
    off = np.zeros(3) if cal is None else cal
    local = lambda p: (np.asarray(p, dtype=float) - origin) @ rot + off  # noqa: E731
    points = [(name, local(p)) for name, p in LANDMARKS_M.items()] + [(BALL_NAME, local(ball[:3]))]
    for team, unum, poses in players:
        points += [(f"{team}/{unum}/{part}", local(poses[part][:3, 3])) for part in PLAYER_PARTS if part in poses]
    lines = _reference_clip(np.array([[local(a), local(b)] for a, b in FIELD_LINES_M]))
    pols = [_reference_polar(p) for _, p in points] + [_reference_polar(p) for seg in lines for p in seg]
    vis = [pol[0] > MIN_DISTANCE_M and abs(pol[1]) <= VIEW_HALF_ANGLE_DEG and abs(pol[2]) <= VIEW_HALF_ANGLE_DEG
           for pol in pols[: len(points)]]
    if rng is not None:
        noise = rng.normal(0.0, 1.0, size=(len(pols), 3)) * np.asarray(NOISE_SIGMA)
        pols = [pol + np.array([n[0] * pol[0] / 100.0, n[1], n[2]]) for pol, n in zip(pols, noise, strict=True)]
    items = [(name, list(pol)) for (name, _), pol, v in zip(points, pols, vis, strict=False) if v]
    line_pols = pols[len(points):]
    items += [("L", [*line_pols[j], *line_pols[j + 1]]) for j in range(0, len(line_pols), 2)]
    return items


def _items_of(text: str) -> list[tuple[str, list[float]]]:
    from agent.protocol.sexp import parse

    out = []
    for item in parse(text)[0][1:]:
        if item[0] == "P":
            team, unum = item[1][1], item[2][1]
            out += [(f"{team}/{unum}/{part[0]}", [float(v) for v in part[1][1:]]) for part in item[3:]]
        elif item[0] == "L":
            out.append(("L", [float(v) for v in item[1][1:] + item[2][1:]]))
        else:
            out.append((item[0], [float(v) for v in item[1][1:]]))
    return out


def _random_head(rng: np.random.Generator) -> np.ndarray:
    yaw, pitch = rng.uniform(-math.pi, math.pi), rng.normal(0.0, 0.5)
    cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
    head = np.eye(4)
    head[:3, :3] = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]]) @ np.array([[1, 0, 0], [0, cp, -sp], [0, sp, cp]])
    head[:3, 3] = (rng.uniform(-16, 16), rng.uniform(-11, 11), rng.uniform(0.1, 0.6))
    return head


@pytest.mark.parametrize("noise", [False, True])
def test_see_text_matches_the_object_by_object_reference(noise: bool) -> None:
    rng = np.random.default_rng(11)
    for trial in range(150):
        head = _random_head(rng)
        ball = np.array([rng.uniform(-15, 15), rng.uniform(-10, 10), 0.042])
        parts = {}
        for part in PLAYER_PARTS[: 2 + trial % 4]:
            pose = np.eye(4)
            pose[:3, 3] = head[:3, 3] + rng.normal(0.0, 1.0, 3)
            parts[part] = pose
        players = [("Team%x", 3, parts)] if trial % 3 else []
        cal = rng.uniform(-0.005, 0.005, 3) if trial % 2 else None
        seed = int(rng.integers(1 << 30))
        got = see_text(head, ball, players, cal, np.random.default_rng(seed) if noise else None)
        want = _reference_see(head, ball, players, cal, np.random.default_rng(seed) if noise else None)
        got_items = _items_of(got)
        assert [name for name, _ in got_items] == [name for name, _ in want]
        for (_, g), (_, v) in zip(got_items, want, strict=True):
            assert g == pytest.approx(v, abs=0.0051)  # the text has 2 decimals
        assert re.fullmatch(r"\(See( \(.*\))?\)", got)


def test_clip_segments_matches_plane_by_plane_clipping() -> None:
    seg = np.random.default_rng(2).normal(0.0, 4.0, (400, 2, 3))
    visible, clipped = clip_segments(seg)
    want = _reference_clip(seg)
    assert int(visible.sum()) == len(want) == len(clipped)
    np.testing.assert_allclose(clipped, np.array(want).reshape(-1, 2, 3), rtol=0, atol=1e-12)


# --------------------------------------------------------------------------- perception text
def _reference_body(tpl, gyro, acc, angles, see, feet) -> str:  # noqa: ANN001
    text = "(GYR (n torso) (rt %.2f %.2f %.2f))(ACC (n torso) (a %.2f %.2f %.2f))" % (*gyro, *acc)
    for name, a in zip(tpl.joint_names, angles, strict=True):
        text += "(HJ (n %s) (ax %.2f))" % (name, a)
        insert = {"hj2": "see", "rlj5": "rf", "llj5": "lf", "rlj6": "rf1", "llj6": "lf1"}.get(name)
        if insert == "see":
            text += see
        elif insert in feet and (tpl.robot_type == 4 or insert in ("rf", "lf")):
            c, f = feet[insert]
            text += "(FRP (n %s) (c %.2f %.2f %.2f) (f %.2f %.2f %.2f))" % (insert, *c, *f)
    return text


@pytest.mark.parametrize("robot_type", [0, 4])
def test_perception_body_matches_the_joint_by_joint_text(robot_type: int) -> None:
    tpl = template_for_type(robot_type)
    rng = np.random.default_rng(robot_type)
    feet_sets = [(), ("lf",), ("rf", "lf"), ("lf1", "rf"), ("lf", "rf", "lf1", "rf1")]
    for k in range(20):
        angles = rng.normal(0.0, 40.0, len(tpl.joint_names)).tolist()
        feet = {key: (rng.normal(0.0, 0.05, 3), rng.normal(0.0, 20.0, 3)) for key in feet_sets[k % 5]}
        see = "(See (B (pol 1.00 2.00 3.00)))" if k % 2 else ""
        gyro, acc = rng.normal(0.0, 5.0, 3), rng.normal(0.0, 5.0, 3)
        assert tpl.body(gyro, acc, angles, see, feet) == _reference_body(tpl, gyro, acc, angles, see, feet)
        frame = tpl.frame(1.5, "(GS (t 0.00))", ["(hear a 1.00 self x)"] if k % 3 == 0 else [], gyro, acc,
                          angles, see, feet)
        assert frame.startswith("(time (now 1.50))(GS (t 0.00))")
        assert frame.endswith(_reference_body(tpl, gyro, acc, angles, see, feet))


# --------------------------------------------------------------------------- agent frames
@pytest.fixture()
def conn_pair():
    a, b = socket.socketpair()
    rec = AgentRecord(agent_id=1, robot_id=0, robot_type=4, unum=None, team_side=None, team_name=None,
                      killed=False, connected_order=1)
    conn = AgentConnection(sock=a, peer="test", record=rec, max_frame_bytes=1 << 20, max_backlog_bytes=1 << 20)
    yield conn
    conn.close()
    b.close()


FRAMES = [
    b"(he1 0.5)(he2 -1e-3)(lle3 2)(lle3 -2)(syn)",
    b"(rle7 0.25)(lae9 1)(foo 3)(he1 1e999)(he2 1.2.3)(he1)(pass)(syn)",
    b"(say hi)(beam 1)(init 2)(syn 1)(scene 3)",
    b"(he1 0.1)(rle7 3)",
]


def _run(conn: AgentConnection, frames: list[bytes], batch: bool, discard: bool) -> tuple[dict, list, tuple]:
    calls: list[tuple[str, float]] = []
    conn.discard_until_syn = discard
    conn.synced = False
    conn.pending_say = conn.pending_init = conn.pending_scene = None
    conn._warned.clear()
    final: dict[str, float] = {}

    def one(rid: int, name: str, v: float) -> None:
        calls.append((name, v))
        final[name] = v

    def many(rid: int, speeds: dict[str, float]) -> None:
        for name, v in speeds.items():
            one(rid, name, v)

    conn.handle_frames(frames, one, many if batch else None)
    state = (conn.synced, conn.discard_until_syn, conn.pending_say, conn.pending_init, sorted(conn._warned))
    return final, sorted(set(calls)), state


@pytest.mark.parametrize("discard", [False, True])
def test_batched_hinge_commands_give_the_same_result_as_one_call_per_command(conn_pair, discard: bool) -> None:
    for k in range(len(FRAMES)):
        frames = FRAMES[k:] + FRAMES[:k]
        assert _run(conn_pair, frames, True, discard)[0::2] == _run(conn_pair, frames, False, discard)[0::2]
    final, _, _ = _run(conn_pair, FRAMES[:1], True, False)
    perceptor = {e: j.perceptor for e, j in joint_by_effector(4).items()}
    assert final == {perceptor["he1"]: 0.5, perceptor["he2"]: -1e-3, perceptor["lle3"]: -2.0}


# --------------------------------------------------------------------------- monitor deltas
def test_delta_in_one_format_matches_row_by_row_formatting() -> None:
    w = SceneGraphWriter()
    w.set_structure([AgentSceneInfo(0, 0, "left", 1)])
    n = w.dynamic_count
    rng = np.random.default_rng(4)
    mats = np.tile(np.eye(4).T.reshape(1, 16), (n, 1))
    mats[:, 12:15] = rng.normal(0.0, 1.0, (n, 3))
    w.full_state(mats)
    for step in range(6):
        new = mats.copy()
        moved = rng.random(n) < 0.5
        new[moved, :3] += rng.normal(0.0, 0.1, (int(moved.sum()), 3))
        new[moved, 12:15] += rng.normal(0.0, 0.1, (int(moved.sum()), 3))
        new[moved, 12] += 0.02  # surely over the threshold
        if step == 4:
            new[2, 13] = np.nan  # a NaN appearing counts as a change
        frags = list(w._delta_frags)
        changed = np.flatnonzero(moved | (np.arange(n) == 2) if step == 4 else moved)
        for i, numbers in zip(changed.tolist(), _format_rows(new[changed]), strict=True):
            frags[w._delta_slots[i]] = w._delta_changed[i] % numbers
        assert w.delta(new) == "".join(frags)
        mats = new



def test_vision_sensor_on_pose_arrays_gives_the_text_of_the_pose_dicts() -> None:
    from types import SimpleNamespace

    from server_stub.perception.vision import VisionSensor

    w = NaoWorld()
    rids = [w.add_robot(0, (0.0, 0.0, 0.4), -90.0), w.add_robot(4, (1.0, 0.5, 0.4), 30.0)]
    for _ in range(3):
        w.step_cycle()
    recs = [SimpleNamespace(agent_id=k, robot_id=rid, killed=False, unum=k + 1, team_name="T%x")
            for k, rid in enumerate(rids)]
    server = SimpleNamespace(agents=recs, cycle=0, structure_version=0)
    sensor = VisionSensor(w, np.random.default_rng(9), noise=True)
    for rec in recs:
        cal = sensor.calibration_m(rec.agent_id)
        state = sensor._rng.bit_generator.state
        got = sensor.see(server, rec)
        sensor._rng.bit_generator.state = state
        players = [(r.team_name, r.unum, w.body_poses(r.robot_id)) for r in recs]
        assert got == see_text(w.body_poses(rec.robot_id)["head"], w.ball_pos_m, players, cal, sensor._rng)
