"""Gait YAML files: the six TFS genes, their time base, the posture and the PD gains.

Format (every key documented in ``docs/tfs-gait.md``)::

    format: tfswalk-gait/1          # optional, checked when present
    name: starter                   # optional
    robot_type: 0                   # the NAO hetero type (0-4) it was made for; absent: 0
    params:                         # the genes, paper order
      ch_deg: 12.0                  # hip offset, deg (+ = thigh forward)
      ck_deg: -30.0                 # knee offset, deg (flexion negative)
      a_deg: 10.0                   # hip amplitude forward portion, deg, >= 0
      b_deg: -10.0                  # hip amplitude backward portion, deg, <= 0
      c_deg: -20.0                  # knee amplitude of the swing half, deg, <= 0
      omega: 0.155                  # phase rate, unit below
    time_base:
      omega_unit: rad_per_cycle     # or rad_per_s
      cycle_s: 0.02
    posture: {raj1: -90.0, laj1: -90.0}   # other joints, deg (unlisted: 0)
    stand_pose: {hip_pitch_deg: 10.0, knee_deg: -20.0}   # or the string "offsets"
    ramp_s: 1.0                     # optional start ramp
    pd:
      kp_per_s: 20.0                # default gains, v[rad/s] = kp*(target-angle)[rad] + kd*(rate error)
      kd: 0.0
      groups: {knee: {kp_per_s: 20.0, kd: 0.0}}
      lead_cycles: 2                # see agent/control/pd.py
      predict_cycles: 1             # optional; 0 = no delay compensation
      target_margin_deg: 1.0
    extras: {arm_swing_gain: 0.0, torso_lean_deg: 0.0, heading_gain_per_deg: 0.0}   # optional, off
    allow_out_of_bounds: false

Floats are written with ``repr`` so a saved gait reloads bit for bit (walking is chaotic).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from agent.gait.tfs import TfsParams
from agent.robot_types import ROBOT_TYPES, joint_by_perceptor

FORMAT_TAG = "tfswalk-gait/1"
GENE_NAMES = ("ch_deg", "ck_deg", "a_deg", "b_deg", "c_deg", "omega")
#: Table I of the paper, (low, high) per gene; omega in rad per 20 ms cycle.
PAPER_BOUNDS: dict[str, tuple[float, float]] = {
    "ch_deg": (-10.0, 30.0),
    "ck_deg": (-50.0, 0.0),
    "a_deg": (0.0, 45.0),
    "b_deg": (-45.0, 0.0),
    "c_deg": (-40.0, 0.0),
    "omega": (0.05, 1.0),
}
OMEGA_UNITS = ("rad_per_cycle", "rad_per_s")
JOINT_GROUPS = ("head", "arm", "hip_yawpitch", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll", "toe")
GAIT_JOINTS = frozenset({"llj3", "llj4", "llj5", "rlj3", "rlj4", "rlj5"})
DEFAULT_POSTURE: dict[str, float] = {"raj1": -90.0, "laj1": -90.0}


class GaitFileError(ValueError):
    """A gait file (or gait data) is invalid; the message names the path and the key."""


@dataclass(frozen=True, slots=True)
class PdGains:
    """Gains of one joint group: v [rad/s] = kp_per_s * e [rad] + kd * e_rate [rad/s]."""

    kp_per_s: float = 20.0
    kd: float = 0.0


@dataclass(frozen=True, slots=True)
class PdConfig:
    """PD settings: default gains, per-group overrides, delay handling, target margin.

    ``lead_cycles``: the target is evaluated this many cycles after the perception's time;
    ``predict_cycles``: the angle is predicted this many cycles ahead of the perception (1: the
    server's one-cycle pipeline delay compensated; 0: plain P(D) on the perceived angle).
    """

    default: PdGains = PdGains()
    groups: Mapping[str, PdGains] = field(default_factory=dict)
    lead_cycles: float = 2.0
    target_margin_deg: float = 1.0
    predict_cycles: float = 1.0

    def gains_for(self, group: str) -> PdGains:
        return self.groups.get(group, self.default)


@dataclass(frozen=True, slots=True)
class Extras:
    """Optional additions to the paper's gait, all off (0) by default.

    ``arm_swing_gain``: each shoulder pitch swings against its own leg like a human's arm,
    ``aj1 = posture - gain * (lj3_same_side - ch)`` (deg). ``torso_lean_deg``: added to both hip
    pitches only (lj5 unchanged), so with the torso leaning forward by that angle the soles stay
    parallel to the ground (lj3 + lj4 + lj5 = lean).

    ``heading_gain_per_deg`` (an extension beyond the paper): closed-loop heading hold from the
    gyro. The walk integrates GYR z (deg/s) into the heading change since PlayOn, psi (deg,
    counter-clockwise positive), and makes the strides unequal: each hip pitch's swing about
    ``ch`` is scaled by ``1 + u`` on the left and ``1 - u`` on the right, with
    ``u = clip(heading_gain_per_deg * psi + heading_integral_gain_per_deg_s * I, +-heading_max_fraction)``
    with I the time integral of psi (deg*s: proportional to the sideways offset a heading error
    has walked up, so the integral term steers back towards the start line); the ankle follows
    so the sole stays parallel. 0 (the default) is the paper's open-loop gait.
    """

    arm_swing_gain: float = 0.0
    torso_lean_deg: float = 0.0
    heading_gain_per_deg: float = 0.0
    heading_integral_gain_per_deg_s: float = 0.0
    heading_max_fraction: float = 0.3


@dataclass(frozen=True, slots=True)
class Gait:
    """A gait: genes, time base, posture, stand pose, PD config, ramp and extras."""

    params: TfsParams
    omega_unit: str = "rad_per_cycle"
    cycle_s: float = 0.02
    posture_deg: Mapping[str, float] = field(default_factory=lambda: dict(DEFAULT_POSTURE))
    #: (hip_pitch_deg, knee_deg) of the stand pose, or None to stand at the gait offsets (ch, ck).
    stand_pose: tuple[float, float] | None = (10.0, -20.0)
    ramp_s: float = 1.0
    pd: PdConfig = PdConfig()
    extras: Extras = Extras()
    name: str = ""
    allow_out_of_bounds: bool = False
    #: the NAO hetero type (0-4) the gait was made (trained) for; a file without the key is type 0
    robot_type: int = 0

    @property
    def genes(self) -> tuple[float, float, float, float, float, float]:
        """(ch, ck, A, B, C, omega) in the file's units."""
        p = self.params
        return (p.ch_deg, p.ck_deg, p.a_deg, p.b_deg, p.c_deg, p.omega)

    @property
    def omega_rad_s(self) -> float:
        """Phase rate in rad per second."""
        if self.omega_unit == "rad_per_s":
            return self.params.omega
        return self.params.omega / self.cycle_s

    @property
    def omega_rad_per_cycle(self) -> float:
        """Phase rate in rad per ``cycle_s`` cycle."""
        return self.omega_rad_s * self.cycle_s

    @property
    def period_s(self) -> float:
        """Gait period (two steps) in seconds."""
        return 2.0 * math.pi / self.omega_rad_s

    @property
    def stand_hip_knee_deg(self) -> tuple[float, float]:
        """(hip pitch, knee) of the stand pose in degrees."""
        if self.stand_pose is None:
            return (self.params.ch_deg, self.params.ck_deg)
        return self.stand_pose

    @classmethod
    def from_genes(cls, genes: Sequence[float], template: Gait) -> Gait:
        """A copy of ``template`` with the six genes (ch, ck, A, B, C, omega) replaced.

        ``omega`` is in the template's ``omega_unit``. Raises :class:`GaitFileError` for a wrong
        count, a non-finite value, or a gene outside ``PAPER_BOUNDS`` unless the template allows it.
        """
        values = list(genes)
        if len(values) != 6:
            raise GaitFileError(f"<genes>: expected 6 genes {GENE_NAMES}, got {len(values)}")
        floats = []
        for name, v in zip(GENE_NAMES, values, strict=True):
            try:
                f = float(v)
            except (TypeError, ValueError) as exc:
                raise GaitFileError(f"<genes>: gene {name} is not a number: {v!r}") from exc
            floats.append(f)
        gait = dataclasses.replace(template, params=TfsParams(*floats))
        validate(gait, "<genes>")
        return gait

    def with_params(self, params: TfsParams) -> Gait:
        return dataclasses.replace(self, params=params)


def _check_robot_type(value: Any, where: str) -> None:
    """:class:`GaitFileError` unless ``value`` is an int robot type 0-4 (not a bool, a float or text)."""
    if isinstance(value, bool) or not isinstance(value, int) or value not in ROBOT_TYPES:
        raise GaitFileError(f"{where}: robot_type must be one of {', '.join(map(str, ROBOT_TYPES))}, got {value!r}")


def validate(gait: Gait, where: str = "<gait>") -> None:
    """Check values and the paper's bounds; raise :class:`GaitFileError` naming ``where``."""
    _check_robot_type(gait.robot_type, where)
    for name in GENE_NAMES:
        v = getattr(gait.params, name)
        if not math.isfinite(v):
            raise GaitFileError(f"{where}: params.{name} must be finite, got {v!r}")
    if gait.omega_unit not in OMEGA_UNITS:
        raise GaitFileError(f"{where}: time_base.omega_unit must be one of {OMEGA_UNITS}, got {gait.omega_unit!r}")
    if not (gait.cycle_s > 0.0 and math.isfinite(gait.cycle_s)):
        raise GaitFileError(f"{where}: time_base.cycle_s must be > 0, got {gait.cycle_s!r}")
    if gait.params.omega <= 0.0:
        raise GaitFileError(f"{where}: params.omega must be > 0, got {gait.params.omega!r}")
    if not (gait.ramp_s >= 0.0 and math.isfinite(gait.ramp_s)):
        raise GaitFileError(f"{where}: ramp_s must be >= 0, got {gait.ramp_s!r}")
    if not gait.allow_out_of_bounds:
        for name in GENE_NAMES:
            lo, hi = PAPER_BOUNDS[name]
            v = gait.omega_rad_per_cycle if name == "omega" else getattr(gait.params, name)
            if not lo <= v <= hi:
                unit = " (rad per 0.02 s cycle)" if name == "omega" else ""
                raise GaitFileError(
                    f"{where}: params.{name} = {v!r}{unit} is outside the paper's bounds [{lo}, {hi}]"
                    " (set allow_out_of_bounds: true to accept it)"
                )


# --------------------------------------------------------------------------- loading


_TOP_KEYS = {
    "format", "name", "robot_type", "params", "time_base", "posture", "stand_pose", "ramp_s", "pd", "extras",
    "allow_out_of_bounds",
}


def _check_keys(d: Mapping[str, Any], allowed: set[str] | tuple[str, ...], where: str, prefix: str) -> None:
    unknown = sorted(str(k) for k in d if k not in allowed)
    if unknown:
        raise GaitFileError(f"{where}: unknown key {prefix}{unknown[0]} (allowed: {', '.join(sorted(allowed))})")


def _mapping(v: Any, where: str, key: str) -> Mapping[str, Any]:
    if not isinstance(v, Mapping):
        raise GaitFileError(f"{where}: {key} must be a mapping, got {type(v).__name__}")
    return v


def _number(v: Any, where: str, key: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise GaitFileError(f"{where}: {key} must be a number, got {type(v).__name__} {v!r}")
    f = float(v)
    if not math.isfinite(f):
        raise GaitFileError(f"{where}: {key} must be finite, got {v!r}")
    return f


def _gains(v: Any, where: str, key: str, base: PdGains) -> PdGains:
    m = _mapping(v, where, key)
    _check_keys(m, {"kp_per_s", "kd"}, where, key + ".")
    kp = _number(m["kp_per_s"], where, key + ".kp_per_s") if "kp_per_s" in m else base.kp_per_s
    kd = _number(m["kd"], where, key + ".kd") if "kd" in m else base.kd
    if kp < 0 or kd < 0:
        raise GaitFileError(f"{where}: {key} gains must be >= 0")
    return PdGains(kp, kd)


def gait_from_dict(data: Any, where: str = "<dict>") -> Gait:
    """Build and validate a :class:`Gait` from parsed YAML; ``where`` names the source."""
    d = _mapping(data, where, "the document")
    if "gaits" in d and "params" not in d:
        count = len(d["gaits"]) if isinstance(d["gaits"], list) else "several"
        raise GaitFileError(f"{where}: a gait set ({count} gaits), not one gait: walk a set with tfswalk compare "
                            "SET.yaml --a stub --b real (or save one of its gaits on its own)")
    _check_keys(d, _TOP_KEYS, where, "")
    if "format" in d and d["format"] != FORMAT_TAG:
        raise GaitFileError(f"{where}: format must be {FORMAT_TAG!r}, got {d['format']!r}")
    name = d.get("name", "")
    if not isinstance(name, str):
        raise GaitFileError(f"{where}: name must be a string, got {type(name).__name__}")
    robot_type = d.get("robot_type", 0)
    _check_robot_type(robot_type, where)
    if "params" not in d:
        raise GaitFileError(f"{where}: missing key params")
    pm = _mapping(d["params"], where, "params")
    _check_keys(pm, GENE_NAMES, where, "params.")
    genes = []
    for g in GENE_NAMES:
        if g not in pm:
            raise GaitFileError(f"{where}: missing key params.{g}")
        genes.append(_number(pm[g], where, f"params.{g}"))
    params = TfsParams(*genes)

    omega_unit, cycle_s = "rad_per_cycle", 0.02
    if "time_base" in d:
        tb = _mapping(d["time_base"], where, "time_base")
        _check_keys(tb, {"omega_unit", "cycle_s"}, where, "time_base.")
        if "omega_unit" in tb:
            omega_unit = tb["omega_unit"]
            if omega_unit not in OMEGA_UNITS:
                raise GaitFileError(f"{where}: time_base.omega_unit must be one of {OMEGA_UNITS}, got {omega_unit!r}")
        if "cycle_s" in tb:
            cycle_s = _number(tb["cycle_s"], where, "time_base.cycle_s")

    posture = dict(DEFAULT_POSTURE)
    if "posture" in d and d["posture"] is not None:
        pd_ = _mapping(d["posture"], where, "posture")
        known = joint_by_perceptor(4)  # type 4 has every joint of the other types plus the toes
        for k, v in pd_.items():
            if k not in known:
                raise GaitFileError(f"{where}: unknown key posture.{k} (a joint perceptor name like raj1)")
            if k in GAIT_JOINTS:
                raise GaitFileError(f"{where}: posture.{k} is driven by the gait and cannot be set")
            val = _number(v, where, f"posture.{k}")
            j = known[k]
            if not j.min_deg <= val <= j.max_deg:
                raise GaitFileError(
                    f"{where}: posture.{k} = {val} is outside the joint range [{j.min_deg}, {j.max_deg}]"
                )
            posture[k] = val

    stand: tuple[float, float] | None = (10.0, -20.0)
    if "stand_pose" in d:
        sp = d["stand_pose"]
        if sp == "offsets":
            stand = None
        else:
            spm = _mapping(sp, where, "stand_pose")
            _check_keys(spm, {"hip_pitch_deg", "knee_deg"}, where, "stand_pose.")
            for k in ("hip_pitch_deg", "knee_deg"):
                if k not in spm:
                    raise GaitFileError(f"{where}: missing key stand_pose.{k}")
            stand = (_number(spm["hip_pitch_deg"], where, "stand_pose.hip_pitch_deg"),
                     _number(spm["knee_deg"], where, "stand_pose.knee_deg"))

    ramp_s = _number(d["ramp_s"], where, "ramp_s") if "ramp_s" in d else 1.0

    pd = PdConfig()
    if "pd" in d:
        pm2 = _mapping(d["pd"], where, "pd")
        _check_keys(pm2, {"kp_per_s", "kd", "groups", "lead_cycles", "target_margin_deg", "predict_cycles"},
                    where, "pd.")
        default = _gains({k: pm2[k] for k in ("kp_per_s", "kd") if k in pm2}, where, "pd", PdGains())
        groups: dict[str, PdGains] = {}
        if "groups" in pm2 and pm2["groups"] is not None:
            gm = _mapping(pm2["groups"], where, "pd.groups")
            for g, gv in gm.items():
                if g not in JOINT_GROUPS:
                    raise GaitFileError(f"{where}: unknown key pd.groups.{g} (groups: {', '.join(JOINT_GROUPS)})")
                groups[g] = _gains(gv, where, f"pd.groups.{g}", default)
        lead = _number(pm2["lead_cycles"], where, "pd.lead_cycles") if "lead_cycles" in pm2 else 2.0
        margin = (_number(pm2["target_margin_deg"], where, "pd.target_margin_deg")
                  if "target_margin_deg" in pm2 else 1.0)
        predict = (_number(pm2["predict_cycles"], where, "pd.predict_cycles")
                   if "predict_cycles" in pm2 else 1.0)
        if lead < 0 or margin < 0 or predict < 0:
            raise GaitFileError(f"{where}: pd.lead_cycles, pd.target_margin_deg and pd.predict_cycles must be >= 0")
        pd = PdConfig(default, groups, lead, margin, predict)

    extras = Extras()
    if "extras" in d and d["extras"] is not None:
        em = _mapping(d["extras"], where, "extras")
        names = {f.name for f in dataclasses.fields(Extras)}
        _check_keys(em, names, where, "extras.")
        extras = Extras(**{k: _number(v, where, f"extras.{k}") for k, v in em.items()})
        if not 0.0 <= extras.heading_max_fraction <= 1.0:
            raise GaitFileError(f"{where}: extras.heading_max_fraction must be in [0, 1], "
                                f"got {extras.heading_max_fraction}")

    allow = d.get("allow_out_of_bounds", False)
    if not isinstance(allow, bool):
        raise GaitFileError(f"{where}: allow_out_of_bounds must be true or false, got {allow!r}")

    gait = Gait(params, omega_unit, cycle_s, posture, stand, ramp_s, pd, extras, name, allow, robot_type)
    validate(gait, where)
    return gait


def gait_to_dict(gait: Gait) -> dict[str, Any]:
    """The YAML document of ``gait`` (plain Python types)."""
    p = gait.params
    out: dict[str, Any] = {"format": FORMAT_TAG}
    if gait.name:
        out["name"] = gait.name
    out["robot_type"] = int(gait.robot_type)
    out["params"] = {g: float(getattr(p, g)) for g in GENE_NAMES}
    out["time_base"] = {"omega_unit": gait.omega_unit, "cycle_s": float(gait.cycle_s)}
    out["posture"] = {k: float(v) for k, v in gait.posture_deg.items()}
    out["stand_pose"] = (
        "offsets" if gait.stand_pose is None
        else {"hip_pitch_deg": float(gait.stand_pose[0]), "knee_deg": float(gait.stand_pose[1])}
    )
    out["ramp_s"] = float(gait.ramp_s)
    out["pd"] = {
        "kp_per_s": float(gait.pd.default.kp_per_s),
        "kd": float(gait.pd.default.kd),
        "groups": {g: {"kp_per_s": float(v.kp_per_s), "kd": float(v.kd)} for g, v in gait.pd.groups.items()},
        "lead_cycles": float(gait.pd.lead_cycles),
        "target_margin_deg": float(gait.pd.target_margin_deg),
    }
    if gait.pd.predict_cycles != 1.0:  # written only where it differs: older files stay as they were
        out["pd"]["predict_cycles"] = float(gait.pd.predict_cycles)
    out["extras"] = {f.name: float(getattr(gait.extras, f.name)) for f in dataclasses.fields(Extras)}
    out["allow_out_of_bounds"] = bool(gait.allow_out_of_bounds)
    return out


class _ReprDumper(yaml.SafeDumper):
    """SafeDumper writing floats with ``repr`` (shortest exact round trip)."""


def _float_representer(dumper: yaml.SafeDumper, value: float) -> yaml.Node:
    if math.isnan(value):
        text = ".nan"
    elif math.isinf(value):
        text = ".inf" if value > 0 else "-.inf"
    else:
        text = repr(value)
        if "e" in text and "." not in text:  # YAML 1.1 needs a dot to read 1e-07 as a float
            mant, exp = text.split("e")
            text = f"{mant}.0e{exp}"
    return dumper.represent_scalar("tag:yaml.org,2002:float", text)


_ReprDumper.add_representer(float, _float_representer)


def dumps_gait(gait: Gait) -> str:
    """The YAML text of ``gait``; floats round-trip exactly."""
    return yaml.dump(gait_to_dict(gait), Dumper=_ReprDumper, sort_keys=False, default_flow_style=False)


def loads_gait(text: str, where: str = "<string>") -> Gait:
    """Parse YAML text into a validated gait."""
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise GaitFileError(f"{where}: not valid YAML: {exc}") from exc
    return gait_from_dict(data, where)


def load_gait(path: str | Path) -> Gait:
    """Load and validate the gait file at ``path``; :class:`GaitFileError` on any problem."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise GaitFileError(f"{p}: cannot read gait file: {exc.strerror or exc}") from exc
    except UnicodeDecodeError as exc:
        raise GaitFileError(f"{p}: gait file is not UTF-8 text") from exc
    return loads_gait(text, str(p))


def save_gait(gait: Gait, path: str | Path) -> None:
    """Write ``gait`` to ``path`` as YAML (floats with full precision)."""
    validate(gait, str(path))
    Path(path).write_text(dumps_gait(gait), encoding="utf-8")


def starter_gait_path() -> Path:
    """Path of the packaged starter gait (``agent/gait/starter.yaml``, installed with the package; the
    repository's ``gaits/starter.yaml`` is the same file for users, kept equal by a test)."""
    return Path(__file__).resolve().parent / "starter.yaml"


def train_template_path() -> Path:
    """Path of the packaged training template (``agent/gait/train-template.yaml``): the starter gait
    with the gyro heading hold on, the template ``tfswalk train`` fills with the GA's genes by default."""
    return Path(__file__).resolve().parent / "train-template.yaml"


def shipped_gait_path(robot_type: int) -> Path:
    """Path of the packaged gait of ``robot_type`` (``agent/gait/shipped/typeN.yaml``, installed with the
    package): the walk ``tfswalk agent --type N --behaviour walk`` takes without ``--gait``. The
    repository's ``gaits/paper-ga.yaml`` (type 0) and ``gaits/typeN.yaml`` (types 1-4) are the same
    files for users, kept equal by a test. ``ValueError`` for a type outside 0-4."""
    if isinstance(robot_type, bool) or not isinstance(robot_type, int) or robot_type not in ROBOT_TYPES:
        raise ValueError(f"robot type must be one of {', '.join(map(str, ROBOT_TYPES))}, got {robot_type!r}")
    return Path(__file__).resolve().parent / "shipped" / f"type{robot_type}.yaml"


def other_type_problem(gait: Gait, robot_type: int, where: str) -> str | None:
    """None when ``gait`` was made for ``robot_type``; else the one-line problem, naming ``where``
    (the gait's source) and both types."""
    if gait.robot_type == robot_type:
        return None
    return (f"{where} is a gait for robot type {gait.robot_type} (its robot_type), not type {robot_type}; "
            "the other type's legs and motors walk it differently")
