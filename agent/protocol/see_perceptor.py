"""The ``See`` perceptor of rcssserver3d 0.7.3, reading direction: its values and their builders.

docs/server-facts.md §3.4. Everything is seen from the NAO's head, in the **head frame** as polar
coordinates (:class:`Polar`): ``distance_m`` (m), ``horizontal_deg`` (deg, 0 straight ahead,
positive to the left), ``vertical_deg`` (deg, positive up). Landmark names are absolute (no
team flip): corner flags :data:`FLAG_NAMES`, goal-post tops :data:`GOAL_POST_NAMES`, ``B`` the
ball; ``P`` a player (team name, uniform number, seen body parts); ``L`` a field line clipped
to the view (two polar endpoints). ``mypos`` / ``myorien`` / ``ballpos`` (world frame, m and
deg) appear only if the server enables them.

Two builders give the same :class:`Vision`:

* :func:`build_vision` takes the parsed See expression's items (the generic path of
  :mod:`agent.protocol.perceptors`) and raises :class:`~agent.protocol.errors.PerceptorError`
  for a known item of the wrong shape; unknown items are kept raw in ``Vision.unknown``;
* :func:`build_vision_text` takes one ``(See ...)`` expression's text: a handful of regexes read
  a block in the server's canonical spelling, anything else goes through
  :func:`agent.protocol.sexp.parse` and :func:`build_vision`.

The writing direction is :func:`agent.protocol.perception_text.format_see`.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

from agent.protocol.errors import PerceptorError
from agent.protocol.perceptor_atoms import ATOM_PATTERN, atom_int, atom_number, atom_vec3
from agent.protocol.sexp import SExpr, parse

__all__ = [
    "FLAG_NAMES",
    "GOAL_POST_NAMES",
    "Polar",
    "SeenLine",
    "SeenObject",
    "SeenPlayer",
    "Vision",
    "build_vision",
    "build_vision_text",
]

#: Corner flags and goal posts the NAO's vision reports (absolute names, docs/server-facts.md §3.4).
FLAG_NAMES = frozenset({"F1L", "F2L", "F1R", "F2R"})
GOAL_POST_NAMES = frozenset({"G1L", "G2L", "G1R", "G2R"})


class Polar(NamedTuple):
    """A seen point in the head frame: distance (m), horizontal angle (deg, + left), vertical (deg, + up)."""

    distance_m: float
    horizontal_deg: float
    vertical_deg: float


@dataclass(slots=True)
class SeenObject:
    """A named landmark or the ball, seen at a polar position in the head frame."""

    name: str
    distance_m: float
    horizontal_deg: float
    vertical_deg: float

    @property
    def pol(self) -> Polar:
        return Polar(self.distance_m, self.horizontal_deg, self.vertical_deg)


@dataclass(slots=True)
class SeenPlayer:
    """A seen robot: its team *name*, its uniform number, and the visible body parts.

    ``parts`` keys: ``head``, ``rlowerarm``, ``llowerarm``, ``rfoot``, ``lfoot`` (each only if in view).
    """

    team: str | None
    unum: int | None
    parts: dict[str, Polar]


@dataclass(slots=True)
class SeenLine:
    """A field line segment clipped to the view, as two polar endpoints (head frame)."""

    start: Polar
    end: Polar


@dataclass(slots=True)
class Vision:
    """``See`` (every 3rd cycle). ``my_pos_m``/``my_orien_deg``/``ball_pos_m`` only if the server enables them."""

    flags: dict[str, SeenObject] = field(default_factory=dict)
    goal_posts: dict[str, SeenObject] = field(default_factory=dict)
    ball: SeenObject | None = None
    players: list[SeenPlayer] = field(default_factory=list)
    lines: list[SeenLine] = field(default_factory=list)
    others: dict[str, SeenObject] = field(default_factory=dict)
    my_pos_m: tuple[float, float, float] | None = None
    my_orien_deg: float | None = None
    ball_pos_m: tuple[float, float, float] | None = None
    unknown: dict[str, list[SExpr]] = field(default_factory=dict)


# --------------------------------------------------------------------------------------------
# The generic builder (parsed expressions).

def _pol(expr: object, what: str) -> Polar:
    if type(expr) is not list or len(expr) != 4 or expr[0] != "pol":
        raise PerceptorError(f"{what}: expected (pol d h v)")
    return Polar(atom_number(expr[1], what), atom_number(expr[2], what), atom_number(expr[3], what))


def build_vision(items: Sequence[SExpr]) -> Vision:
    """The ``Vision`` of a parsed See expression's ``items`` (the expression without its name)."""
    vision = Vision()
    for item in items:
        if type(item) is not list or not item or type(item[0]) is not str:
            raise PerceptorError("See: every item must be a named list")
        name = item[0]
        if name == "L":
            if len(item) != 3:
                raise PerceptorError("See L: expected two (pol ...) endpoints")
            vision.lines.append(SeenLine(_pol(item[1], "See L"), _pol(item[2], "See L")))
        elif name == "P":
            team: str | None = None
            unum: int | None = None
            parts: dict[str, Polar] = {}
            for sub in item[1:]:
                if type(sub) is not list or len(sub) != 2 or type(sub[0]) is not str:
                    raise PerceptorError("See P: items must be (name value)")
                key, val = sub
                if key == "team":
                    if type(val) is not str:
                        raise PerceptorError("See P team: expected a name")
                    team = val
                elif key == "id":
                    unum = atom_int(val, "See P id")
                else:
                    parts[key] = _pol(val, f"See P {key}")
            vision.players.append(SeenPlayer(team, unum, parts))
        elif name in ("mypos", "ballpos"):
            if len(item) != 4:
                raise PerceptorError(f"See {name}: expected 3 numbers")
            vec = atom_vec3(item[1], item[2], item[3], f"See {name}")
            if name == "mypos":
                vision.my_pos_m = vec
            else:
                vision.ball_pos_m = vec
        elif name == "myorien":
            if len(item) != 2:
                raise PerceptorError("See myorien: expected 1 number")
            vision.my_orien_deg = atom_number(item[1], "See myorien")
        elif len(item) == 2 and type(item[1]) is list and item[1] and item[1][0] == "pol":
            p = _pol(item[1], f"See {name}")
            obj = SeenObject(name, p[0], p[1], p[2])
            if name == "B":
                vision.ball = obj
            elif name in FLAG_NAMES:
                vision.flags[name] = obj
            elif name in GOAL_POST_NAMES:
                vision.goal_posts[name] = obj
            else:
                vision.others[name] = obj
        else:
            vision.unknown.setdefault(name, []).append(item)
    return vision


# --------------------------------------------------------------------------------------------
# The fast reader: See blocks in canonical spelling.

_A = ATOM_PATTERN
_POL_TEXT = rf"\(pol ({_A}) ({_A}) ({_A})\)"
_POL_PLAIN = rf"\(pol {_A} {_A} {_A}\)"
_SEE_OBJ_RE = re.compile(rf" \(({_A}) {_POL_TEXT}\)")
# one item: (NAME (pol ..)) or (L (pol ..) (pol ..)) [groups 1-7], or a player [groups 8-10]
_SEE_ITEM_RE = re.compile(
    rf" \(({_A}) {_POL_TEXT}(?: {_POL_TEXT})?\)"
    rf"| \(P \(team ({_A})\) \(id ({_A})\)((?: \({_A} {_POL_PLAIN}\))*)\)"
)
# names whose one-(pol) form the generic builder treats differently (errors): never fast
_SEE_SPECIAL = frozenset({"L", "P", "mypos", "ballpos", "myorien"})
_P_SPECIAL = frozenset({"team", "id"})


def _simple_vision(see_text: str) -> Vision | None:
    """:func:`build_vision` of a See block of ``(NAME (pol d h v))``, ``(L (pol ..) (pol ..))`` and
    ``(P (team T) (id N) (PART (pol ..))..)`` items in canonical spelling (same result); None for
    anything else (the generic builder then decides, errors included)."""
    end = len(see_text) - 1
    if not see_text.startswith("(See") or see_text[end] != ")":
        return None
    vision = Vision()
    flags = vision.flags
    goal_posts = vision.goal_posts
    others = vision.others
    lines = vision.lines
    pos = 4
    try:
        for m in _SEE_ITEM_RE.finditer(see_text, 4, end):
            if m.start() != pos:
                return None
            pos = m.end()
            name, d, h, v, d2, h2, v2, team, unum, parts_text = m.groups()
            if name is None:
                parts: dict[str, Polar] = {}
                for key, pd, ph, pv in _SEE_OBJ_RE.findall(parts_text):
                    if key in _P_SPECIAL:
                        return None
                    parts[key] = Polar(float(pd), float(ph), float(pv))
                vision.players.append(SeenPlayer(team, atom_int(unum, "See P id"), parts))
            elif d2 is not None:
                if name != "L":
                    return None
                lines.append(SeenLine(Polar(float(d), float(h), float(v)), Polar(float(d2), float(h2), float(v2))))
            elif name in _SEE_SPECIAL:
                return None
            else:
                obj = SeenObject(name, float(d), float(h), float(v))
                if name == "B":
                    vision.ball = obj
                elif name in FLAG_NAMES:
                    flags[name] = obj
                elif name in GOAL_POST_NAMES:
                    goal_posts[name] = obj
                else:
                    others[name] = obj
    except (ValueError, PerceptorError):
        return None
    if pos != end:
        return None
    return vision


def build_vision_text(see_text: str) -> Vision:
    """The ``Vision`` of one ``(See ...)`` expression's text (ParseError / PerceptorError on bad input).

    The regex reader when the block is in canonical spelling, else the S-expression parse and
    :func:`build_vision`; both give the same result.
    """
    vision = _simple_vision(see_text)
    if vision is not None:
        return vision
    see = parse(see_text)[0]
    if type(see) is not list:  # cannot happen for text the See regex matched
        raise PerceptorError("See: not a list")
    return build_vision(see[1:])
