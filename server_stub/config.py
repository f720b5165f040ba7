"""Settings of the stub server (``StubConfig``), shared by the CLI, the launcher and the tests.

Defaults are the *training* settings: sync mode on, real time off, beam noise off, any field
position allowed for beams, automatic referee off. They differ from a stock rcssserver3d
0.7.3 in the ways listed in the field comments (docs/server-facts.md §7.3, §10.3, §15 "trial-mode
settings").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from agent.protocol.framing import DEFAULT_MAX_FRAME_BYTES
from agent.protocol.timing import CYCLE_S, MONITOR_EVERY_CYCLES, VISION_EVERY_PERCEPTIONS
from server_stub.physics.model import DEFAULT_TIMESTEP_S
from server_stub.physics.params import DEFAULT_PHYSICS, PhysicsParams

__all__ = ["CYCLE_S", "MONITOR_EVERY_CYCLES", "VISION_EVERY_PERCEPTIONS", "StubConfig", "StubSettings", "check_substep"]


#: Examples of valid MuJoCo steps (s) for messages: 0.02 s / N for N = 1, 2, 4, 5, 8, 10, 20.
VALID_SUBSTEPS_TEXT = tuple(f"{CYCLE_S / n:g}" + (" (the default)" if math.isclose(CYCLE_S / n, DEFAULT_TIMESTEP_S)
                                                  else "") for n in (1, 2, 4, 5, 8, 10, 20))


def check_substep(substep_s: float, name: str = "substep_s") -> None:
    """``ValueError`` unless ``substep_s`` (s) is positive and divides the 0.02 s cycle into whole MuJoCo steps."""
    ok = math.isfinite(substep_s) and 0.0 < substep_s <= CYCLE_S
    if not ok or abs(CYCLE_S / substep_s - round(CYCLE_S / substep_s)) > 1e-6:
        steps = f" ({CYCLE_S} / {substep_s!r} = {CYCLE_S / substep_s:.3g} steps)" if ok else ""
        raise ValueError(f"{name} must divide the {CYCLE_S} s cycle into whole steps, i.e. be {CYCLE_S} s / N "
                         f"for a whole N: {', '.join(VALID_SUBSTEPS_TEXT)}, ...; got {substep_s!r}{steps}")


@dataclass(frozen=True, slots=True)
class StubConfig:
    """Everything a :class:`server_stub.server.StubServer` needs to know before it starts.

    ``agent_port``/``monitor_port`` 0 means "any free port" (the bound port is then read from
    the server). ``substep_s`` is the MuJoCo step inside one 0.02 s cycle. ``seed`` seeds vision
    and beam noise (None = from the OS). ``free_run``: in sync mode, step even while no agent
    has a robot (the real server does; the stub waits by default so that ``now`` starts near 0
    and no core burns idle). ``start_any_field_position``: beams may go anywhere (stock 0.7.3:
    False, x clamped to the own half). ``beam_noise_xy_m``/``beam_noise_deg`` are used only when
    ``beam_noise`` is True (upstream values 0.05 m / 10 deg, uniform). ``sync`` and ``realtime``
    may both be on (as in the real server: wait for every agent *and* for the wall clock).
    """

    host: str = "127.0.0.1"
    agent_port: int = 3100
    monitor_port: int = 3200
    sync: bool = True
    realtime: bool = False
    substep_s: float = DEFAULT_TIMESTEP_S
    seed: int | None = None
    vision_noise: bool = True
    #: send the See perceptor (off for the trainer's own stubs: the walk never looks)
    vision: bool = True
    beam_noise: bool = False
    beam_noise_xy_m: float = 0.05
    beam_noise_deg: float = 10.0
    start_any_field_position: bool = True
    referee: bool = False
    free_run: bool = False
    #: Sync mode: how long one pass of the cycle's read loop waits for data from any agent before it
    #: checks whether all are synced (rcssserver3d's ``mReadTimeout``: 1 s), s.
    sync_read_timeout_s: float = 1.0
    render_dir: str | None = None
    #: With ``render_dir``: a PNG frame every this many cycles (5 = 10 frames per simulated second).
    render_every_cycles: int = 5
    max_frame_bytes: int = DEFAULT_MAX_FRAME_BYTES
    log_level: str = "INFO"
    #: Bytes of unsent perceptions kept per agent before new frames for it are dropped.
    max_send_backlog_bytes: int = 8 * 1024 * 1024
    #: Extra soccer parameters (half time etc.) for the optional referee.
    half_time_s: float = 300.0
    #: MuJoCo contact / motor / solver / auto-disable settings (``--physics KEY=VALUE``).
    physics: PhysicsParams = DEFAULT_PHYSICS

    def __post_init__(self) -> None:
        for name in ("agent_port", "monitor_port"):
            port = getattr(self, name)
            if not isinstance(port, int) or not 0 <= port <= 65535:
                raise ValueError(f"{name} must be an integer in 0..65535, got {port!r}")
        check_substep(self.substep_s)
        if not isinstance(self.render_every_cycles, int) or self.render_every_cycles < 1:
            raise ValueError(f"render_every_cycles must be an integer >= 1, got {self.render_every_cycles!r}")
        if self.max_frame_bytes <= 0:
            raise ValueError(f"max_frame_bytes must be > 0, got {self.max_frame_bytes}")
        if not (self.sync_read_timeout_s > 0):
            raise ValueError(f"sync_read_timeout_s must be > 0, got {self.sync_read_timeout_s}")
        if not (self.half_time_s > 0):
            raise ValueError(f"half_time_s must be > 0, got {self.half_time_s}")

    def with_changes(self, **changes: object) -> StubConfig:
        """A copy with some fields replaced (validated again)."""
        return replace(self, **changes)  # type: ignore[arg-type]


#: the stub options :class:`StubSettings` reads back (``tfswalk stub`` flags and their negations)
_SETTING_FLAGS = {"--vision": ("vision", True), "--no-vision": ("vision", False),
                  "--vision-noise": ("vision_noise", True), "--no-vision-noise": ("vision_noise", False)}


@dataclass(frozen=True, slots=True)
class StubSettings:
    """The settings of a stub that a trainer walks trials on: a ``tfswalk stub`` process started
    with :meth:`args`, or the in-process engine's world built from the same fields.

    The defaults are the trainer's own stubs: no See perceptor and no vision noise (a walk never
    looks; the trials are the same bits, with less work per cycle), the MuJoCo step of the stub
    (``timestep_s`` None: ``DEFAULT_TIMESTEP_S``) and ``physics``, ``KEY=VALUE`` settings of
    :class:`~server_stub.physics.params.PhysicsParams` applied in order. ``extra_args``: other
    ``tfswalk stub`` options, passed to a stub process as they are (the in-process engine, which
    builds its world from the fields, cannot follow them).
    """

    vision: bool = False
    vision_noise: bool = False
    timestep_s: float | None = None
    physics: tuple[str, ...] = ()
    extra_args: tuple[str, ...] = ()

    @property
    def substep_s(self) -> float:
        """The MuJoCo step, s."""
        return DEFAULT_TIMESTEP_S if self.timestep_s is None else self.timestep_s

    def args(self) -> tuple[str, ...]:
        """The ``tfswalk stub`` options of these settings."""
        out: tuple[str, ...] = () if self.vision_noise else ("--no-vision-noise",)
        out += () if self.vision else ("--no-vision",)
        if self.timestep_s is not None:
            out += ("--timestep", repr(float(self.timestep_s)))
        for item in self.physics:
            out += ("--physics", item)
        return out + self.extra_args

    def with_physics(self, items: tuple[str, ...] | list[str]) -> StubSettings:
        """These settings with ``items`` appended to ``physics``."""
        return replace(self, physics=(*self.physics, *items))

    @classmethod
    def from_args(cls, args: tuple[str, ...] | list[str], base: StubSettings | None = None) -> StubSettings:
        """``base`` (default: the trainer's) with the stub options ``args`` applied (``--[no-]vision``,
        ``--[no-]vision-noise``, ``--timestep S``, ``--physics K=V``, values also as ``--opt=V``);
        ``ValueError`` naming any other option."""
        out = base if base is not None else cls()
        rest = list(args)
        while rest:
            arg = rest.pop(0)
            if arg in _SETTING_FLAGS:
                name, value = _SETTING_FLAGS[arg]
                out = replace(out, **{name: value})
                continue
            name, eq, inline = arg.partition("=")
            if name not in ("--timestep", "--physics"):
                raise ValueError(f"stub option {arg!r} is not a trial setting (--[no-]vision, --[no-]vision-noise, "
                                 "--timestep S, --physics KEY=VALUE)")
            value = inline if eq else (rest.pop(0) if rest else None)
            if value is None:
                raise ValueError(f"stub option {name} needs a value")
            if name == "--timestep":
                try:
                    timestep = float(value)
                except ValueError:
                    raise ValueError(f"stub option --timestep: {value!r} is not a number of seconds") from None
                check_substep(timestep, "--timestep")
                out = replace(out, timestep_s=timestep)
            else:
                out = out.with_physics((value,))
        return out
