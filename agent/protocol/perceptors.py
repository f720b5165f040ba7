"""Typed perception messages of rcssserver3d 0.7.3 (docs/server-facts.md §3).

``parse_perception(frame)`` turns one agent-port frame into a :class:`Perception`; the
writing direction is :mod:`agent.protocol.perception_text`.

Frames and units: gyro rates in deg/s and accelerations in m/s^2 in the **torso frame**
(x = robot's right, y = forward, z = up); joint angles in degrees; foot-force centres in m
and forces in N in the **foot frame**; vision (:class:`~agent.protocol.see_perceptor.Vision`,
read by :mod:`agent.protocol.see_perceptor`) in the **head frame** as polar coordinates
(``distance_m``; ``horizontal_deg``: 0 straight ahead, positive to the left;
``vertical_deg``: positive up). ``sim_time_s`` is the simulation time (``time now``),
``game_time_s`` the game clock of ``GS`` (frozen in BeforeKickOff).

Two paths give identical results:

* a fast path: when the whole frame consists of the common perceptors in the server's
  canonical spelling (``time``, ``GS``, ``GYR``, ``ACC``, ``HJ``, ``FRP``, plus ``See`` and
  ``hear``), a handful of compiled regexes extract the values directly; the ``See`` block is
  located and handed to :func:`~agent.protocol.see_perceptor.build_vision_text`;
* the generic path: :func:`agent.protocol.sexp.parse` and a builder per perceptor, used for
  anything else (other spacing, unknown perceptors, malformed frames).

Unknown perceptors are kept raw in ``Perception.unknown`` (logged once per name); a known
perceptor with a wrong shape raises :class:`PerceptorError`.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Sequence
from dataclasses import dataclass, field

from agent.protocol.errors import ParseError, PerceptorError
from agent.protocol.perceptor_atoms import ATOM_PATTERN, atom_int, atom_number, atom_vec3
from agent.protocol.play_modes import PLAY_MODE_INDEX
from agent.protocol.see_perceptor import Vision, build_vision, build_vision_text
from agent.protocol.sexp import SExpr, parse

__all__ = [
    "Acceleration",
    "ForceResistance",
    "PerceivedGameState",
    "GyroRate",
    "Heard",
    "Perception",
    "parse_perception",
    "parse_perception_fast",
    "parse_perception_generic",
]

_log = logging.getLogger(__name__)


@dataclass(slots=True)
class PerceivedGameState:
    """The ``GS`` perceptor, the game state as an agent perceives it.

    ``unum``/``team`` only in the one GS after init; ``team`` is 'left', 'right' or None.

    ``play_mode`` is the server's string (unknown modes kept verbatim; ``play_mode_index`` is None for them).
    ``extra`` holds items this parser does not know, as text.
    """

    unum: int | None = None
    team: str | None = None
    score_left: int | None = None
    score_right: int | None = None
    game_time_s: float | None = None
    play_mode: str | None = None
    extra: dict[str, str] = field(default_factory=dict)

    @property
    def play_mode_index(self) -> int | None:
        return None if self.play_mode is None else PLAY_MODE_INDEX.get(self.play_mode)


@dataclass(slots=True)
class GyroRate:
    """``GYR``: angular velocity of body ``name`` in its own frame (x right, y forward, z up), deg/s."""

    name: str
    rate_deg_s: tuple[float, float, float]


@dataclass(slots=True)
class Acceleration:
    """``ACC``: proper acceleration of ``name`` in its frame, m/s^2 (about (0, 0, 9.81) at rest)."""

    name: str
    accel_m_s2: tuple[float, float, float]


@dataclass(slots=True)
class ForceResistance:
    """``FRP`` of foot ``lf``/``rf`` (toes ``lf1``/``rf1``): centre of pressure (m) and force (N), foot frame.

    Absent from the perception when the foot has no contact.
    """

    name: str
    centre_m: tuple[float, float, float]
    force_n: tuple[float, float, float]


@dataclass(slots=True)
class Heard:
    """``hear``: speaker's team label (None in the unlabelled form), game time, direction, message.

    ``direction_deg`` is None when ``is_self`` (the agent's own message); otherwise the direction
    to the speaker in the listener's team field frame, degrees.
    """

    team: str | None
    game_time_s: float
    is_self: bool
    direction_deg: float | None
    message: str


@dataclass(slots=True)
class Perception:
    """Everything in one agent-port frame. Missing perceptors are None / empty.

    ``joint_angles_deg`` is keyed by perceptor name (``hj1``, ``rlj3``, ``llj7``, ...);
    ``foot_forces`` by ``lf``/``rf``/``lf1``/``rf1``; ``unknown`` maps a perceptor name to the
    raw expressions (each the whole expression, name first) of that name.
    ``vision_text``: the raw ``(See ...)`` text when the frame was parsed with ``vision=False``
    (then ``vision`` is None until :meth:`parsed_vision` builds it).
    """

    sim_time_s: float | None = None
    game_state: PerceivedGameState | None = None
    gyro: GyroRate | None = None
    accel: Acceleration | None = None
    joint_angles_deg: dict[str, float] = field(default_factory=dict)
    foot_forces: dict[str, ForceResistance] = field(default_factory=dict)
    vision: Vision | None = None
    heard: list[Heard] = field(default_factory=list)
    unknown: dict[str, list[SExpr]] = field(default_factory=dict)
    vision_text: str | None = None

    def parsed_vision(self) -> Vision | None:
        """``vision``, built from ``vision_text`` on first use if the frame was parsed lazily."""
        if self.vision is None and self.vision_text is not None:
            self.vision = build_vision_text(self.vision_text)
            self.vision_text = None
        return self.vision


# --------------------------------------------------------------------------------------------
# Builders shared by both paths (they take atoms / S-expressions, never raw text).

def _build_game_state(pairs: Sequence[tuple[object, object]]) -> PerceivedGameState:
    gs = PerceivedGameState()
    for key, value in pairs:
        if type(value) is not str:
            raise PerceptorError(f"GS item {key!r}: value must be an atom")
        if key == "unum":
            gs.unum = atom_int(value, "GS unum")
        elif key == "team":
            gs.team = value if value in ("left", "right") else None
        elif key == "sl":
            gs.score_left = atom_int(value, "GS sl")
        elif key == "sr":
            gs.score_right = atom_int(value, "GS sr")
        elif key == "t":
            gs.game_time_s = atom_number(value, "GS t")
        elif key == "pm":
            gs.play_mode = value
        else:
            gs.extra[str(key)] = value
    return gs


def _build_heard(atoms: Sequence[object]) -> Heard:
    """``atoms`` = the expression without its name: [TEAM] TIME (self|DIR) MESSAGE."""
    if any(type(a) is not str for a in atoms):
        raise PerceptorError("hear: items must be atoms")
    if len(atoms) == 4:
        team: str | None = str(atoms[0])
        t, d, msg = atoms[1], atoms[2], atoms[3]
    elif len(atoms) == 3:
        team = None
        t, d, msg = atoms
    else:
        raise PerceptorError(f"hear: expected 3 or 4 items, got {len(atoms)}")
    game_time_s = atom_number(t, "hear time")
    if d == "self":
        return Heard(team, game_time_s, True, None, str(msg))
    return Heard(team, game_time_s, False, atom_number(d, "hear direction"), str(msg))


_logged_unknown: set[str] = set()


def _note_unknown(perception: Perception, name: str, expr: list[SExpr]) -> None:
    perception.unknown.setdefault(name, []).append(expr)
    if name not in _logged_unknown:
        _logged_unknown.add(name)
        _log.info("unknown perceptor %r kept raw (logged once)", name)


def _named(expr: list[SExpr], key: str, what: str) -> list[SExpr]:
    """The sub-list ``(key ...)`` of ``expr`` (PerceptorError if absent)."""
    for sub in expr[1:]:
        if type(sub) is list and sub and sub[0] == key:
            return sub
    raise PerceptorError(f"{what}: missing ({key} ...)")


def _name_of(expr: list[SExpr], what: str) -> str:
    sub = _named(expr, "n", what)
    if len(sub) != 2 or type(sub[1]) is not str:
        raise PerceptorError(f"{what}: (n NAME) expected")
    return sub[1]


def _triple(expr: list[SExpr], key: str, what: str) -> tuple[float, float, float]:
    sub = _named(expr, key, what)
    if len(sub) != 4:
        raise PerceptorError(f"{what}: ({key} x y z) expected")
    return atom_vec3(sub[1], sub[2], sub[3], what)


def _perception_from_exprs(exprs: list[SExpr]) -> Perception:
    p = Perception()
    for expr in exprs:
        if type(expr) is not list or not expr or type(expr[0]) is not str:
            raise PerceptorError("perceptor expressions must start with a name")
        name = expr[0]
        if name == "HJ":
            sub = _named(expr, "ax", "HJ")
            if len(sub) != 2:
                raise PerceptorError("HJ: (ax ANGLE) expected")
            p.joint_angles_deg[_name_of(expr, "HJ")] = atom_number(sub[1], "HJ ax")
        elif name == "time":
            sub = _named(expr, "now", "time")
            if len(sub) != 2:
                raise PerceptorError("time: (now T) expected")
            p.sim_time_s = atom_number(sub[1], "time now")
        elif name == "GS":
            pairs = []
            for sub in expr[1:]:
                if type(sub) is not list or len(sub) != 2 or type(sub[0]) is not str:
                    raise PerceptorError("GS: items must be (name value)")
                pairs.append((sub[0], sub[1]))
            p.game_state = _build_game_state(pairs)
        elif name == "GYR":
            p.gyro = GyroRate(_name_of(expr, "GYR"), _triple(expr, "rt", "GYR"))
        elif name == "ACC":
            p.accel = Acceleration(_name_of(expr, "ACC"), _triple(expr, "a", "ACC"))
        elif name == "FRP":
            frp_name = _name_of(expr, "FRP")
            p.foot_forces[frp_name] = ForceResistance(frp_name, _triple(expr, "c", "FRP"), _triple(expr, "f", "FRP"))
        elif name == "See":
            p.vision = build_vision(expr[1:])
        elif name == "hear":
            p.heard.append(_build_heard(expr[1:]))
        else:
            _note_unknown(p, name, expr)
    return p


# --------------------------------------------------------------------------------------------
# Fast path: canonical server spelling only (single spaces, no separators between perceptors).

_A = ATOM_PATTERN


def _fast_patterns(capture: bool) -> dict[str, str]:
    """The canonical spellings; with ``capture`` False every group is non-capturing."""
    v = f"({_A})" if capture else _A
    gs_items = rf"((?: \({_A} {_A}\))*)" if capture else rf"(?: \({_A} {_A}\))*"
    hear_items = rf"((?: {_A})+)" if capture else rf"(?: {_A})+"
    d1 = r"\([^()]*+\)"
    d2 = rf"\((?:[^()]++|{d1})*+\)"
    d3 = rf"\((?:[^()]++|{d2})*+\)"
    return {
        "HJ": rf"\(HJ \(n {v}\) \(ax {v}\)\)",
        "time": rf"\(time \(now {v}\)\)",
        "GS": rf"\(GS{gs_items}\)",
        "GYR": rf"\(GYR \(n {v}\) \(rt {v} {v} {v}\)\)",
        "ACC": rf"\(ACC \(n {v}\) \(a {v} {v} {v}\)\)",
        "FRP": rf"\(FRP \(n {v}\) \(c {v} {v} {v}\) \(f {v} {v} {v}\)\)",
        # See nests 4 levels deep ((See (P (head (pol ...))))): a balanced block up to that depth.
        "See": rf"\(See(?:[^()]++|{d3})*+\)",
        "hear": rf"\(hear{hear_items}\)",
    }


_CAP = _fast_patterns(True)
# Everything but See: the See block is located first and the text around it checked.
_FULL_RE = re.compile("(?:" + "|".join(v for k, v in _fast_patterns(False).items() if k != "See") + ")*+")
_TIME = _CAP["time"]
_GS = _CAP["GS"]
_GYR = _CAP["GYR"]
_ACC = _CAP["ACC"]
_HJ = _CAP["HJ"]
_FRP = _CAP["FRP"]
_HEAR = _CAP["hear"]
_SEE = _CAP["See"]
_TIME_RE = re.compile(_TIME)
_GS_RE = re.compile(_GS)
_GS_ITEM_RE = re.compile(rf"\(({_A}) ({_A})\)")
_GYR_RE = re.compile(_GYR)
_ACC_RE = re.compile(_ACC)
_HJ_RE = re.compile(_HJ)
_FRP_RE = re.compile(_FRP)
_HEAR_RE = re.compile(_HEAR)
_SEE_RE = re.compile(_SEE)
def _text_of(frame: bytes | bytearray | memoryview | str) -> str:
    if isinstance(frame, str):
        return frame
    raw = bytes(frame)
    try:
        return raw.decode("ascii")
    except UnicodeDecodeError as exc:
        raise ParseError(f"non-ASCII byte 0x{raw[exc.start]:02x}", exc.start) from None


def parse_perception_fast(frame: bytes | bytearray | memoryview | str, *, vision: bool = True) -> Perception | None:
    """The fast path alone: a Perception, or None when the frame is not in canonical form.

    ``vision=False`` keeps the See block as text (``Perception.vision_text``) for a reader
    that needs it rarely or never; ``Perception.parsed_vision()`` builds it on demand.
    """
    text = _text_of(frame)
    if not text or not text.isprintable():
        return None
    see_at = text.find("(See")
    if see_at < 0:
        if _FULL_RE.fullmatch(text) is None:
            return None
        see_text = None
    else:
        m = _SEE_RE.match(text, see_at)
        if m is None:
            return None
        see_end = m.end()
        if _FULL_RE.fullmatch(text, 0, see_at) is None or _FULL_RE.fullmatch(text, see_end) is None:
            return None
        see_text = m.group()
    p = Perception()
    num = atom_number
    try:
        p.joint_angles_deg = {n: float(v) for n, v in _HJ_RE.findall(text)}
    except ValueError:
        for n, v in _HJ_RE.findall(text):
            p.joint_angles_deg[n] = num(v, "HJ ax")
    times = _TIME_RE.findall(text)
    if times:
        p.sim_time_s = num(times[-1], "time now")
    gs = _GS_RE.findall(text)
    if gs:
        p.game_state = _build_game_state(_GS_ITEM_RE.findall(gs[-1]))
    gyr = _GYR_RE.findall(text)
    if gyr:
        n, x, y, z = gyr[-1]
        p.gyro = GyroRate(n, (num(x, "GYR"), num(y, "GYR"), num(z, "GYR")))
    acc = _ACC_RE.findall(text)
    if acc:
        n, x, y, z = acc[-1]
        p.accel = Acceleration(n, (num(x, "ACC"), num(y, "ACC"), num(z, "ACC")))
    if "(FRP" in text:
        for n, cx, cy, cz, fx, fy, fz in _FRP_RE.findall(text):
            p.foot_forces[n] = ForceResistance(n, atom_vec3(cx, cy, cz, "FRP"), atom_vec3(fx, fy, fz, "FRP"))
    if "(hear" in text:
        p.heard = [_build_heard(atoms.split()) for atoms in _HEAR_RE.findall(text)]
    if see_text is not None:
        if vision:
            p.vision = build_vision_text(see_text)
        else:
            p.vision_text = see_text
    return p


def parse_perception_generic(frame: bytes | bytearray | memoryview | str) -> Perception:
    """The generic path alone (S-expression parse, then a builder per perceptor)."""
    return _perception_from_exprs(parse(frame))


def parse_perception(frame: bytes | bytearray | memoryview | str, *, vision: bool = True) -> Perception:
    """Parse one agent-port frame. Raises :class:`ParseError` / :class:`PerceptorError` on bad input.

    ``vision=False``: a canonical See block is kept as text and built only on demand
    (``Perception.parsed_vision()``); frames off the fast path are parsed whole.
    """
    p = parse_perception_fast(frame, vision=vision)
    if p is not None:
        return p
    return parse_perception_generic(frame)
