"""Model of the rcssserver3d monitor stream: scene graph (full + partial) and game state.

Reference: ``docs/server-facts.md`` §8. Every monitor frame is three S-expressions:
``(predicates…)``, a header ``(RSG 0 1)`` (full state) or ``(RDS 0 1)`` (partial update)
and ``(nodes…)``. The partial tree mirrors the last full tree **by child index**; a
transform's ``(SLT m0 … m15)`` replaces the stored local matrix when present and
``(setVisible 0|1)`` toggles a mesh. A partial update whose shape differs from the model
(other child count, a mesh where the model has a transform, …) is not applied: the model
sets :attr:`SceneGraph.needs_full_state` and ignores scene deltas until the next full state
(the client then sends ``(reqfullstate)``). It never raises for that. A partial frame of a
shape the model has matched before is applied from its text, without a parse tree
(:mod:`agent.protocol.scene_graph.delta_text`); the result is the same.

What the model gives out (:class:`~agent.protocol.scene_graph.snapshot.MonitorSnapshot`,
:class:`~agent.protocol.scene_graph.snapshot.AgentPose`,
:class:`~agent.protocol.scene_graph.snapshot.MonitorGameState`) is defined in
:mod:`agent.protocol.scene_graph.snapshot`.

Objects are found by content, not by index (lesson 4 of ``docs/server-facts.md`` (Trials and peers)):

* ball = the transform whose child mesh loads a path ending in ``soccerball.obj``;
* agent = a top-level subtree holding a mesh ``models/naobody<T>.obj``; ``T`` = robot type,
  team from the materials ``matLeft`` / ``matRight``, unum from ``matNum<N>`` (both appear
  only after ``init``; before that the agent has team/unum ``None``); torso = the transform
  two levels above the naobody mesh. World poses compose all ancestor transforms, so a
  non-identity agent top node is handled.

Frames and conventions: world/field frame (x towards the right goal, y to the top touch
line, z up, metres). SLT matrices are column-major: m0..m2 = local x axis (robot's right
for the torso), m4..m6 = local y axis (robot's forward), m8..m10 = local z axis (up),
m12..m14 = translation. ``yaw_deg`` of an agent = heading of the torso's forward (+y body)
axis in the world xy plane, ``atan2(fy, fx)``: 0 = facing world +x, +90 = facing +y,
range (-180, 180]. (The trainer ``move`` command's ROT differs by 90°, see
:mod:`agent.protocol.trainer_commands`.)

Numbers arrive in C++ ``%g`` style (``-4.37114e-08``, ``-0``); a ``nan``/``inf`` or an
unparsable number keeps the previous value and is counted in :attr:`SceneGraph.nan_count`
/ :attr:`SceneGraph.invalid_value_count`.
"""

from __future__ import annotations

import logging
import math
import re
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from agent.protocol.errors import ProtocolError
from agent.protocol.scene_graph.delta_text import DeltaSkeletons, ascii_text, slt_values, split_delta
from agent.protocol.scene_graph.snapshot import AgentPose, Foul, MonitorGameState, MonitorSnapshot, yaw_deg_from_matrix
from agent.protocol.sexp import parse

__all__ = [
    "SceneGraph",
    "SceneGraphError",
    "SceneNode",
]

_log = logging.getLogger(__name__)

_IDENTITY16: tuple[float, ...] = (1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0)
_NAOBODY_RE = re.compile(r"(?:^|/)naobody(\d+)\.obj$")
_MATNUM_RE = re.compile(r"^matNum(\d+)$")
_MESH_KINDS = frozenset({"StaticMesh", "SMN"})
_FOUL_TEAMS = {1: "Left", 2: "Right"}


class SceneGraphError(ProtocolError):
    """A monitor frame that is not ``(predicates)(RSG|RDS …)(nodes)``."""


class SceneNode:
    """One written node of the monitor scene graph.

    ``kind``: ``TRF`` (transform), ``StaticMesh``, ``SMN`` (primitive mesh), ``Light``, another
    name the server wrote, or ``root`` for the top-level list. ``slt``: the local 4x4 matrix
    as 16 column-major floats (transforms only). ``mesh``: the ``load`` path of a mesh;
    ``materials``: ``resetMaterials`` / ``sMat`` names.
    """

    __slots__ = ("kind", "slt", "visible", "mesh", "materials", "children")

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self.slt: list[float] | None = None
        self.visible = True
        self.mesh: str | None = None
        self.materials: tuple[str, ...] = ()
        self.children: list[SceneNode] = []

    def matrix(self) -> np.ndarray:
        """Local 4x4 homogeneous matrix (identity for a node without SLT)."""
        values = self.slt if self.slt is not None else _IDENTITY16
        return np.array(values, dtype=float).reshape(4, 4).T

    def __repr__(self) -> str:
        extra = f" mesh={self.mesh!r}" if self.mesh else ""
        return f"SceneNode({self.kind}{extra}, {len(self.children)} children)"


@dataclass(slots=True)
class _AgentIndex:
    top_index: int
    torso_chain: list[SceneNode]
    robot_type: int
    team: str | None
    unum: int | None
    body_mesh: SceneNode


def _is_node(expr: object) -> bool:
    return isinstance(expr, list) and bool(expr) and expr[0] == "nd"


def _to_int(token: object) -> int:
    if not isinstance(token, str):
        raise ValueError(f"expected a number, got {token!r}")
    return int(float(token))


class SceneGraph:
    """Scene graph + game state of one monitor connection.

    Feed every frame, in order, to :meth:`apply_frame` (raw bytes/str) or
    :meth:`apply_parsed` (output of :func:`agent.protocol.sexp.parse`). Query
    :meth:`ball_pos_m`, :meth:`agents`, :attr:`game` or take a :meth:`snapshot`.
    """

    def __init__(self) -> None:
        self.root: SceneNode | None = None
        self.game = MonitorGameState()
        self.needs_full_state = False
        self.frames_applied = 0
        self.full_states_applied = 0
        self.partial_updates_applied = 0
        self.partial_updates_skipped = 0
        self.mismatches = 0
        self.nan_count = 0
        self.invalid_value_count = 0
        self.new_fouls: list[Foul] = []
        self.last_frame_full = False
        self._ball_chain: list[SceneNode] | None = None
        self._agents: list[_AgentIndex] = []
        # fast partial-update path: the model's nodes in pre-order, and the known delta skeletons
        # (delta text without its SLT/setVisible items) with the node owning each position
        self._flat_nodes: list[SceneNode] = []
        self._skeletons = DeltaSkeletons()

    # ------------------------------------------------------------------ input
    def apply_frame(self, data: bytes | str) -> str:
        """Parse and apply one monitor frame; returns ``"full"``, ``"partial"`` or ``"skipped"``.

        Raises :class:`agent.protocol.errors.ParseError` on bad S-expression syntax and
        :class:`SceneGraphError` on a frame that is not predicates/header/nodes.
        """
        text: str | None = None
        if self.root is not None and not self.needs_full_state:
            text = ascii_text(data)
            if text is not None:
                result = self._apply_delta_fast(text)
                if result is not None:
                    return result
        result = self.apply_parsed(parse(data))
        if result == "partial" and text is not None:
            self._skeletons.learn(text, len(self._flat_nodes))
        return result

    def apply_parsed(self, exprs: Sequence[object]) -> str:
        """Apply one already-parsed frame (see :meth:`apply_frame`)."""
        if len(exprs) != 3:
            raise SceneGraphError(f"monitor frame has {len(exprs)} top-level expressions, expected 3")
        predicates, header, nodes = exprs
        if not isinstance(predicates, list) or not isinstance(nodes, list):
            raise SceneGraphError("monitor frame: predicates and nodes must be lists")
        if not isinstance(header, list) or not header or header[0] not in ("RSG", "RDS"):
            raise SceneGraphError(f"monitor frame header is {header!r}, expected (RSG …) or (RDS …)")
        self.new_fouls = []
        self._apply_predicates(predicates)
        self.frames_applied += 1
        if header[0] == "RSG":
            self._apply_full(nodes)
            self.last_frame_full = True
            return "full"
        self.last_frame_full = False
        if self.root is None or self.needs_full_state:
            self.needs_full_state = True
            self.partial_updates_skipped += 1
            return "skipped"
        updates: list[tuple[SceneNode, str, object]] = []
        if not self._collect_partial(self.root, nodes, updates):
            self.mismatches += 1
            self.needs_full_state = True
            self.partial_updates_skipped += 1
            _log.info("monitor partial update does not match the scene graph; full state needed")
            return "skipped"
        for node, attr, value in updates:
            setattr(node, attr, value)
        self.partial_updates_applied += 1
        return "partial"

    # ------------------------------------------------------- fast partial path
    def _apply_delta_fast(self, text: str) -> str | None:
        """Apply a partial frame whose node skeleton is known (same result as the generic path).

        The delta tree mirrors the model, so once a delta with a given skeleton was matched by
        the generic path, every later delta with the same skeleton has its ``(nd`` lists in the
        model's pre-order: each SLT / setVisible item belongs to the node owning its position.
        Returns None (nothing changed) whenever the generic path must decide.
        """
        if not self._skeletons:
            return None
        split = split_delta(text)
        if split is None:
            return None
        h, items, skeleton = split
        owners = self._skeletons.owners(skeleton)
        if owners is None:
            return None
        nodes = self._flat_nodes
        slt_nodes: list[SceneNode] = []
        slt_texts: list[str] = []
        visible: list[tuple[SceneNode, str]] = []
        for pos, what, content in items:
            node_id = owners[pos]
            if node_id < 0:
                return None
            node = nodes[node_id]
            if what == "SLT":
                if node.kind in _MESH_KINDS:
                    return None
                slt_nodes.append(node)
                slt_texts.append(content)
            else:
                visible.append((node, content))
        contents = " ".join(slt_texts)
        # the skeleton is printable (it was learnt from a printable frame); the items must be too
        if not contents.isprintable() or any(not c.isprintable() for _, c in visible):
            return None
        try:
            head = parse(text[:h])
        except ProtocolError:
            return None
        if len(head) != 1 or not isinstance(head[0], list):
            return None
        # from here on this is exactly what the generic path does
        self.new_fouls = []
        self._apply_predicates(head[0])
        self.frames_applied += 1
        self.last_frame_full = False
        values = slt_values(contents, slt_texts)
        if values is not None:
            new_slts = [values[i:i + 16] for i in range(0, len(values), 16)]
        else:
            new_slts = [self._parse_slt(["SLT", *c.split()], n.slt) for n, c in zip(slt_nodes, slt_texts, strict=True)]
        updates: list[tuple[SceneNode, str, object]] = [(n, "slt", v) for n, v in zip(slt_nodes, new_slts, strict=True)]
        for node, content in visible:
            atoms = content.split()
            updates.append((node, "visible", bool(atoms) and atoms[0] != "0"))
        for node, attr, value in updates:
            setattr(node, attr, value)
        self.partial_updates_applied += 1
        return "partial"

    # ------------------------------------------------------------ predicates
    def _apply_predicates(self, predicates: list[object]) -> None:
        game = self.game
        for pred in predicates:
            if not isinstance(pred, list) or not pred or not isinstance(pred[0], str):
                self.invalid_value_count += 1
                continue
            name = pred[0]
            args = pred[1:]
            try:
                if name == "time":
                    value = float(args[0])
                    if math.isfinite(value):
                        game.game_time_s = value
                    else:
                        self.nan_count += 1
                elif name == "play_mode":
                    game.play_mode_index = _to_int(args[0])
                elif name == "play_modes":
                    modes = tuple(a for a in args if isinstance(a, str))
                    if modes:
                        game.play_modes = modes
                elif name == "half":
                    game.half = _to_int(args[0])
                elif name == "score_left":
                    game.score_left = _to_int(args[0])
                elif name == "score_right":
                    game.score_right = _to_int(args[0])
                elif name == "team_left":
                    game.team_left = str(args[0])
                elif name == "team_right":
                    game.team_right = str(args[0])
                elif name == "foul":
                    foul = Foul(_to_int(args[0]), _to_int(args[1]), _FOUL_TEAMS.get(_to_int(args[2])),
                                _to_int(args[3]))
                    if all(f.index != foul.index for f in game.fouls[-32:]):
                        game.fouls.append(foul)
                        self.new_fouls.append(foul)
                elif name.startswith("pass_mode_score_wait_"):
                    value = float(args[0])
                    if math.isfinite(value):
                        game.pass_mode_wait_s[name.rsplit("_", 1)[1]] = value
                    else:
                        self.nan_count += 1
                elif len(args) == 1 and isinstance(args[0], str):
                    value = float(args[0])
                    if math.isfinite(value):
                        game.field_params[name] = value
                    else:
                        self.nan_count += 1
            except (ValueError, IndexError, TypeError):
                self.invalid_value_count += 1

    # ------------------------------------------------------------ full state
    def _parse_slt(self, item: list[object], previous: list[float] | None) -> list[float]:
        """16 floats of an SLT; non-finite/unparsable entries keep the previous matrix."""
        if len(item) != 17:
            self.invalid_value_count += 1
            return previous if previous is not None else list(_IDENTITY16)
        try:
            values = list(map(float, item[1:]))  # type: ignore[arg-type]
        except (ValueError, TypeError):
            self.invalid_value_count += 1
            return previous if previous is not None else list(_IDENTITY16)
        total = sum(values)  # finite sum => every value finite (nan/inf propagate)
        if total - total != 0.0 and not all(math.isfinite(v) for v in values):
            self.nan_count += 1
            return previous if previous is not None else list(_IDENTITY16)
        return values

    def _build(self, expr: list[object], old: SceneNode | None) -> SceneNode:
        node = SceneNode("")
        child_index = 0
        for item in expr[1:]:
            if isinstance(item, str):
                if not node.kind:
                    node.kind = item
                continue
            if not isinstance(item, list) or not item:
                continue
            head = item[0]
            if head == "nd":
                old_child = None
                if old is not None and child_index < len(old.children):
                    old_child = old.children[child_index]
                node.children.append(self._build(item, old_child))
                child_index += 1
            elif head == "SLT":
                node.slt = self._parse_slt(item, old.slt if old is not None else None)
            elif head == "setVisible":
                node.visible = len(item) > 1 and item[1] != "0"
            elif head == "load" and len(item) > 1 and isinstance(item[1], str):
                node.mesh = item[1]
            elif head == "resetMaterials" or head == "sMat":
                node.materials = tuple(m for m in item[1:] if isinstance(m, str))
        if not node.kind:
            node.kind = "TRF" if node.slt is not None else "node"
        return node

    def _apply_full(self, nodes: list[object]) -> None:
        root = SceneNode("root")
        old_root = self.root
        for i, expr in enumerate(e for e in nodes if _is_node(e)):
            old = old_root.children[i] if old_root is not None and i < len(old_root.children) else None
            root.children.append(self._build(expr, old))  # type: ignore[arg-type]
        self.root = root
        self._flat_nodes = list(_iter_preorder(root))
        self._skeletons.clear()
        self.needs_full_state = False
        self.full_states_applied += 1
        self._index_objects()

    def _index_objects(self) -> None:
        """Find the ball and the agents in the new tree (kept until the next full state)."""
        assert self.root is not None
        self._ball_chain = None
        self._agents = []
        for top_index, top in enumerate(self.root.children):
            chain: list[SceneNode] = [top]
            if self._ball_chain is None:
                found = _find_mesh_chain(top, chain, lambda m: m.endswith("soccerball.obj"))
                if found is not None:
                    self._ball_chain = found[:-1]  # the transforms down to the mesh's parent
                    continue
            found = _find_mesh_chain(top, [top], lambda m: _NAOBODY_RE.search(m) is not None)
            if found is None:
                continue
            mesh = found[-1]
            if len(found) < 3:
                _log.warning("naobody mesh at top node %d has no torso transform above it", top_index)
                continue
            torso_chain = found[:-2]
            match = _NAOBODY_RE.search(mesh.mesh or "")
            robot_type = int(match.group(1)) if match else 0
            team, unum = _team_and_unum(top, mesh)
            self._agents.append(_AgentIndex(top_index, torso_chain, robot_type, team, unum, mesh))

    # --------------------------------------------------------- partial state
    def _collect_partial(self, model: SceneNode, nodes: list[object],
                         updates: list[tuple[SceneNode, str, object]]) -> bool:
        """Match the RDS list ``nodes`` against ``model.children``; False on any shape mismatch."""
        children = model.children
        i = 0
        for expr in nodes:
            if not _is_node(expr):
                continue
            if i >= len(children):
                return False
            if not self._collect_node(children[i], expr, updates):  # type: ignore[arg-type]
                return False
            i += 1
        return i == len(children)

    def _collect_node(self, model: SceneNode, expr: list[object],
                      updates: list[tuple[SceneNode, str, object]]) -> bool:
        children = model.children
        child_i = 0
        for item in expr[1:]:
            if isinstance(item, str):
                if item in _MESH_KINDS or model.kind in _MESH_KINDS:
                    if item != model.kind:
                        return False
                continue
            if not isinstance(item, list) or not item:
                continue
            head = item[0]
            if head == "nd":
                if child_i >= len(children):
                    return False
                if not self._collect_node(children[child_i], item, updates):
                    return False
                child_i += 1
            elif head == "SLT":
                if model.kind in _MESH_KINDS:
                    return False
                updates.append((model, "slt", self._parse_slt(item, model.slt)))
            elif head == "setVisible":
                updates.append((model, "visible", len(item) > 1 and item[1] != "0"))
        return child_i == len(children)

    # ---------------------------------------------------------------- output
    @property
    def has_full_state(self) -> bool:
        return self.root is not None

    def ball_matrix(self) -> np.ndarray | None:
        """World 4x4 pose of the ball transform, or None if no ball in the scene."""
        if self._ball_chain is None:
            return None
        return _compose(self._ball_chain)

    def ball_pos_m(self) -> tuple[float, float, float] | None:
        m = self.ball_matrix()
        if m is None:
            return None
        return (float(m[0, 3]), float(m[1, 3]), float(m[2, 3]))

    def agents(self) -> list[AgentPose]:
        """Torso pose of every agent in the scene, in scene order."""
        poses: list[AgentPose] = []
        for idx in self._agents:
            m = _compose(idx.torso_chain)
            poses.append(AgentPose(
                team=idx.team, unum=idx.unum, robot_type=idx.robot_type,
                pos_m=(float(m[0, 3]), float(m[1, 3]), float(m[2, 3])),
                yaw_deg=yaw_deg_from_matrix(m),
                up=(float(m[0, 2]), float(m[1, 2]), float(m[2, 2])),
                matrix=m, top_index=idx.top_index,
            ))
        return poses

    def agent(self, team: str, unum: int) -> AgentPose | None:
        for pose in self.agents():
            if pose.team == team and pose.unum == unum:
                return pose
        return None

    def part_matrix(self, top_index: int, mesh_suffix: str) -> np.ndarray | None:
        """World pose of the transform holding the first mesh ending in ``mesh_suffix`` under
        top-level node ``top_index`` (e.g. an agent's ``rfoot.obj``); None if absent."""
        if self.root is None or not 0 <= top_index < len(self.root.children):
            return None
        top = self.root.children[top_index]
        found = _find_mesh_chain(top, [top], lambda m: m.endswith(mesh_suffix))
        if found is None:
            return None
        return _compose(found[:-1])

    def snapshot(self, frame_index: int | None = None) -> MonitorSnapshot:
        """Immutable view of the current state (``frame_index`` defaults to frames applied − 1)."""
        assigned: dict[tuple[str, int], AgentPose] = {}
        unassigned: list[AgentPose] = []
        for pose in self.agents():
            if pose.team is not None and pose.unum is not None:
                assigned[(pose.team, pose.unum)] = pose
            else:
                unassigned.append(pose)
        game = self.game
        return MonitorSnapshot(
            frame_index=self.frames_applied - 1 if frame_index is None else frame_index,
            game_time_s=game.game_time_s,
            play_mode=game.play_mode,
            ball_pos_m=self.ball_pos_m(),
            agents=assigned,
            half=game.half,
            score_left=game.score_left,
            score_right=game.score_right,
            full_state=self.last_frame_full,
            stale=self.needs_full_state,
            unassigned_agents=tuple(unassigned),
        )


def _find_mesh_chain(node: SceneNode, chain: list[SceneNode],
                     accept: Callable[[str], bool]) -> list[SceneNode] | None:
    """Depth-first search for a mesh whose path ``accept``s; returns the node chain ending at it."""
    for child in node.children:
        chain.append(child)
        if child.mesh is not None and accept(child.mesh):
            return list(chain)
        found = _find_mesh_chain(child, chain, accept)
        if found is not None:
            return found
        chain.pop()
    return None


def _iter_preorder(root: SceneNode) -> Iterator[SceneNode]:
    """Every node under ``root`` (root excluded) in pre-order."""
    stack = list(reversed(root.children))
    while stack:
        node = stack.pop()
        yield node
        stack.extend(reversed(node.children))


def _iter_meshes(node: SceneNode) -> Iterator[SceneNode]:
    for child in node.children:
        if child.mesh is not None:
            yield child
        yield from _iter_meshes(child)


def _team_and_unum(top: SceneNode, body_mesh: SceneNode) -> tuple[str | None, int | None]:
    """Team from matLeft/matRight, unum from matNum<N> (the body mesh first, then any mesh)."""
    team: str | None = None
    unum: int | None = None
    for mesh in [body_mesh, *_iter_meshes(top)]:
        for mat in mesh.materials:
            if team is None and mat == "matLeft":
                team = "Left"
            elif team is None and mat == "matRight":
                team = "Right"
            elif unum is None:
                match = _MATNUM_RE.match(mat)
                if match:
                    unum = int(match.group(1))
        if team is not None and unum is not None:
            break
    return team, unum


def _compose(chain: list[SceneNode]) -> np.ndarray:
    """World matrix = product of the local matrices from the top node down the chain."""
    result: np.ndarray | None = None
    for node in chain:
        if node.slt is None:
            continue
        m = np.array(node.slt, dtype=float).reshape(4, 4).T
        result = m if result is None else result @ m
    return np.eye(4) if result is None else result
