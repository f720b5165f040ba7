"""The text side of the monitor model's fast path for partial (``RDS``) frames: no parse tree.

A partial frame mirrors the model's tree node for node (docs/server-facts.md §8.4), and in a
stream most partial frames have the same shape: only the contents of their ``(SLT m0 … m15)``
and ``(setVisible 0|1)`` items change. With those items cut out, what is left of the node text
(the *skeleton*) is the same from frame to frame. Once the generic path has matched a delta
against the model, :class:`DeltaSkeletons` remembers its skeleton with, per position, the
pre-order index of the node an item cut out there belongs to; a later delta with the same
skeleton can then be applied item by item without building a tree
(:meth:`agent.protocol.scene_graph.reader.SceneGraph.apply_frame`).

Everything here is about text: positions are character offsets into a skeleton, node indices
count the model's nodes in pre-order (the top-level list itself excluded), SLT values are the
16 column-major floats of a local matrix (translation in metres). Any text that is not in the
canonical spelling gives None, and the generic path decides.
"""

from __future__ import annotations

import re

__all__ = ["MAX_SKELETONS", "DeltaSkeletons", "ascii_text", "skeleton_owners", "slt_values", "split_delta"]

_DELTA_ITEM_RE = re.compile(r"\((SLT|setVisible) ([^()]*)\)")
_RDS_HEADER_RE = re.compile(r"\(RDS(?: [^()]*)?\)")
_SKELETON_TOKEN_RE = re.compile(r"\(|\)|[^\s()]+")
#: Skeletons kept per model; all are forgotten when one more would not fit.
MAX_SKELETONS = 16


class DeltaSkeletons:
    """The skeletons of the partial frames one model has matched, each with its owners table.

    Valid for one tree: the model clears it on every full state. ``len()`` = skeletons known.
    """

    __slots__ = ("_owners",)

    def __init__(self) -> None:
        self._owners: dict[str, list[int]] = {}

    def __len__(self) -> int:
        return len(self._owners)

    def clear(self) -> None:
        self._owners.clear()

    def owners(self, skeleton: str) -> list[int] | None:
        """The owners table of a known skeleton (see :func:`skeleton_owners`), else None."""
        return self._owners.get(skeleton)

    def learn(self, text: str, node_count: int) -> None:
        """Remember the skeleton of a partial frame the generic path has just matched.

        ``node_count``: the model's nodes (pre-order, top-level list excluded). Frames that are
        not printable or not canonical, and skeletons of another node count, are not kept.
        """
        if not text.isprintable():
            return
        split = split_delta(text)
        if split is None:
            return
        skeleton = split[2]
        if skeleton in self._owners:
            return
        owners = skeleton_owners(skeleton, node_count)
        if owners is None:
            return
        if len(self._owners) >= MAX_SKELETONS:
            self._owners.clear()
        self._owners[skeleton] = owners


def split_delta(text: str) -> tuple[int, list[tuple[int, str, str]], str] | None:
    """Header start, items ``(skeleton position, "SLT"|"setVisible", content)`` and skeleton
    (the node text without those items) of an RDS frame text, or None when not canonical.

    The skeleton is everything after the ``(RDS ...)`` header with each ``(SLT ...)`` /
    ``(setVisible ...)`` item cut out; an item's position is where it was cut, counted in the
    skeleton.
    """
    h = text.find("(RDS")
    if h < 0:
        return None
    m = _RDS_HEADER_RE.match(text, h)
    if m is None:
        return None
    body = text[m.end():]
    items: list[tuple[int, str, str]] = []
    if "(setVisible" in body:
        parts = _DELTA_ITEM_RE.split(body)
        pos = len(parts[0])
        for k in range(1, len(parts), 3):
            items.append((pos, parts[k], parts[k + 1]))
            pos += len(parts[k + 2])
        skeleton = "".join(parts[0::3])
    else:
        pieces = body.split("(SLT ")
        rests = [pieces[0]]
        pos = len(pieces[0])
        for piece in pieces[1:]:
            content, close, rest = piece.partition(")")
            if not close or "(" in content:
                return None
            items.append((pos, "SLT", content))
            rests.append(rest)
            pos += len(rest)
        skeleton = "".join(rests)
    return h, items, skeleton


def skeleton_owners(skeleton: str, node_count: int) -> list[int] | None:
    """Per position of a delta skeleton, the pre-order index of the node an item put there belongs to.

    -1 where an item would not be a direct item of a node (inside an atom, before a list's
    head, in the outer list). None unless the skeleton is the canonical shape: one outer list
    holding only ``(nd …)`` lists, which hold atoms and ``(nd …)`` lists, ``node_count`` in all.
    """
    owners = [-1] * (len(skeleton) + 1)
    stack: list[int] = []
    pending = False  # a list was opened and its head not read yet
    outer_done = False
    next_id = 0
    state = -1
    last_end = 0
    for m in _SKELETON_TOKEN_RE.finditer(skeleton):
        start, end = m.span()
        for p in range(last_end, start + 1):
            owners[p] = state
        tok = m.group()
        if tok == "(":
            if not stack:
                if outer_done:
                    return None
                stack.append(-1)
            else:
                if pending:
                    return None
                stack.append(-1)
                pending = True
            state = -1
        elif tok == ")":
            if pending:
                return None
            stack.pop()
            if not stack:
                outer_done = True
            state = stack[-1] if len(stack) > 1 else -1
        else:
            if pending:
                if tok != "nd":
                    return None
                stack[-1] = next_id
                next_id += 1
                pending = False
                state = stack[-1]
            elif len(stack) <= 1:
                return None
        last_end = end
    if stack or not outer_done or next_id != node_count:
        return None
    for p in range(last_end, len(skeleton) + 1):
        owners[p] = -1
    return owners


def slt_values(contents: str, slt_texts: list[str]) -> list[float] | None:
    """All SLT numbers at once when every SLT is 16 single-spaced finite numbers, else None."""
    for c in slt_texts:
        if c.count(" ") != 15:
            return None
    atoms = contents.split(" ")
    if "" in atoms:
        return None
    try:
        values = list(map(float, atoms))
    except ValueError:
        return None
    total = sum(values)
    if total - total != 0.0:  # a nan/inf somewhere (or an overflow): the per-SLT rules decide
        return None
    return values


def ascii_text(data: bytes | bytearray | memoryview | str) -> str | None:
    """The frame as text if it is pure ASCII, else None (the generic parser reports the error)."""
    if isinstance(data, str):
        return data if data.isascii() else None
    raw = bytes(data)
    return raw.decode("ascii") if raw.isascii() else None
