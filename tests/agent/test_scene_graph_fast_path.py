"""The scene graph's fast partial-update path gives exactly the generic path's model, frame by frame."""

from __future__ import annotations

import random

import pytest
from captures import monitor_stream  # noqa: E402

from agent.protocol.errors import ProtocolError
from agent.protocol.scene_graph.reader import SceneGraph, SceneNode
from agent.protocol.sexp import parse


def _stream() -> list[str]:
    return [frame for _, frame in monitor_stream()]


def _state(sg: SceneGraph) -> tuple[object, ...]:
    nodes: list[tuple[object, ...]] = []

    def walk(n: SceneNode) -> None:
        nodes.append((n.kind, None if n.slt is None else tuple(n.slt), n.visible, n.mesh, n.materials))
        for c in n.children:
            walk(c)

    if sg.root is not None:
        walk(sg.root)
    snap = sg.snapshot()
    poses = [(p, p.matrix.tobytes()) for p in [*snap.agents.values(), *snap.unassigned_agents]]
    return (tuple(nodes), repr(snap), poses, sg.nan_count, sg.invalid_value_count, sg.mismatches,
            sg.needs_full_state, sg.frames_applied, sg.partial_updates_applied, sg.partial_updates_skipped,
            sg.full_states_applied, repr(sg.game), sg.new_fouls)


def _apply_both(fast: SceneGraph, generic: SceneGraph, frame: str) -> str:
    r_fast = fast.apply_frame(frame)
    r_generic = generic.apply_parsed(parse(frame))
    assert r_fast == r_generic
    assert _state(fast) == _state(generic)
    return r_fast


def _slt_text(rng: random.Random) -> str:
    return " ".join(rng.choice(["0", "-0", "1", f"{rng.uniform(-3, 3):.6g}", f"{rng.uniform(-1, 1) * 1e-7:g}"])
                    for _ in range(16))


def _delta(root: SceneNode, rng: random.Random, predicates: str, weird: str | None = None) -> str:
    """A delta of the model's shape: SLTs on a random subset of the transforms, maybe one odd item."""
    flat: list[SceneNode] = []

    def node(n: SceneNode) -> str:
        flat.append(n)
        parts = ["(nd"]
        mesh = n.kind in ("StaticMesh", "SMN")
        if mesh:
            parts.append(f" {n.kind}")
            if rng.random() < 0.2:
                parts.append(f" (setVisible {rng.choice('01')})")
        elif rng.random() < 0.4:
            parts.append(f" (SLT {_slt_text(rng)})")
        parts.extend(node(c) for c in n.children)
        parts.append(")")
        return "".join(parts)

    body = "(" + "".join(node(c) for c in root.children) + ")"
    if weird is not None:
        # put the odd item right after a random node head
        at = [i for i in range(len(body)) if body.startswith("(nd", i)]
        i = rng.choice(at) + 3
        body = body[:i] + weird + body[i:]
    return predicates + "(RDS 0 1)" + body


def test_fast_path_equals_the_generic_path_on_every_captured_frame() -> None:
    fast, generic = SceneGraph(), SceneGraph()
    results = [_apply_both(fast, generic, frame) for frame in _stream()]
    assert results.count("partial") > 20
    # the later deltas went the fast way: their skeleton was learnt from the first one
    assert fast._skeletons


def test_fast_path_is_taken_for_a_repeated_delta_and_gives_the_generic_model() -> None:
    frames = _stream()
    full = next(f for f in frames if "(RSG" in f and "naobody" in f)
    delta = max((f for f in frames if "(RDS" in f), key=len)
    fast, generic = SceneGraph(), SceneGraph()
    _apply_both(fast, generic, full)
    _apply_both(fast, generic, delta)
    assert fast._apply_delta_fast(delta) == "partial"  # known skeleton now
    generic.apply_parsed(parse(delta))
    assert _state(fast) == _state(generic)


WEIRD_ITEMS = [
    None, None, None,
    " (SLT nan 0 0 0 0 1 0 0 0 0 1 0 5 5 0.4 1)",
    " (SLT 1e400 0 0 0 0 1 0 0 0 0 1 0 5 5 0.4 1)",
    " (SLT 1 0 0 0 0 1 0 0 0 0 1 0 5 5 0.4)",
    " (SLT 1 0 0 0 0 1 0 0 0 0 1 0 5 5 0.4 1 7)",
    " (SLT 1  0 0 0 0 1 0 0 0 0 1 0 5 5 0.4 1)",
    " (SLT x 0 0 0 0 1 0 0 0 0 1 0 5 5 0.4 1)",
    " (SLT 1 0 0 0 0 1 0 0 0 0 1 0 5 5 (0.4) 1)",
    " (SLT)",
    " (setVisible 0)",
    " (setVisible)",
    " (setVisible )",
    " StaticMesh",
    " (foo 1 2)",
    " (nd)",
]


@pytest.mark.parametrize("seed", range(6))
def test_fast_path_equals_the_generic_path_on_random_and_odd_deltas(seed: int) -> None:
    rng = random.Random(seed)
    frames = _stream()
    full = next(f for f in frames if "(RSG" in f and "naobody" in f)
    fast, generic = SceneGraph(), SceneGraph()
    _apply_both(fast, generic, full)
    for step in range(60):
        assert fast.root is not None
        if fast.needs_full_state:
            _apply_both(fast, generic, full)
        weird = WEIRD_ITEMS[step % len(WEIRD_ITEMS)] if rng.random() < 0.5 else None
        predicates = rng.choice(["((time 1.5))", "((time nan))", "((time 2)(play_mode 3)(score_left 1))"])
        _apply_both(fast, generic, _delta(fast.root, rng, predicates, weird))
    assert fast.partial_updates_applied > 10


def test_non_ascii_and_control_characters_take_the_generic_path() -> None:
    frames = _stream()
    full = next(f for f in frames if "(RSG" in f and "naobody" in f)
    delta = max((f for f in frames if "(RDS" in f), key=len)
    fast, generic = SceneGraph(), SceneGraph()
    for f in (full, delta, delta):
        _apply_both(fast, generic, f)
    i = delta.index("(SLT ") + 6
    tab = delta[:i] + "\t" + delta[i:]
    assert fast._apply_delta_fast(tab) is None
    _apply_both(fast, generic, tab)
    control = delta[:i] + "\x01" + delta[i:]
    assert fast._apply_delta_fast(control) is None
    with pytest.raises(ProtocolError):
        fast.apply_frame(control)
    with pytest.raises(ProtocolError):
        fast.apply_frame(control.encode("ascii")[:-5] + b"\xe9))")
