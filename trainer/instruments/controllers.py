"""Named controllers for the sim-vs-real instrument: the agent settings a gait's genes are walked with.

A stand-in must rank gaits like the real server for whatever agent a team brings, so the instrument
walks its gait sets under several controllers and reports each apart. A controller is a gait template
(``agent/gait/*.yaml``: posture, stand pose, PD, extras) that the six genes fill:

* ``open-loop``: the starter template (P control at 20 /s with a two-cycle lead, the standard stand
  pose, no feedback): what the gait sets are walked with unless they name a template.
* ``heading-hold``: the training template (the starter plus the gyro heading hold): our agent as it trains.
* ``p-nolead``: P control at 20 /s on the last perceived angle, no lag compensation, open loop.
* ``p-lead1``: P control at 20 /s aiming one cycle ahead, with the angle predicted over the
  server's one-cycle delay: the one-cycle lag compensation.
* ``own-pose``: ``p-lead1`` that stands in the gait's own zero-amplitude pose (ch, ck) for the settle
  before PlayOn instead of the standard stand.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from typing import Any

__all__ = ["CONTROLLERS", "DEFAULT_CONTROLLER", "controller_template"]

Template = dict[str, Any]


def _starter() -> Template:
    from agent.gait.gait_file import gait_to_dict, load_gait, starter_gait_path

    return gait_to_dict(load_gait(starter_gait_path()))


def _training() -> Template:
    from agent.gait.gait_file import gait_to_dict, load_gait
    from trainer.runs.config import TRAIN_TEMPLATE

    return gait_to_dict(load_gait(TRAIN_TEMPLATE))


def _with(base: Callable[[], Template], name: str, pd: dict[str, Any] | None = None,
          stand_pose: Any = None) -> Callable[[], Template]:
    def make() -> Template:
        t = copy.deepcopy(base())
        t["name"] = name
        if pd:
            t["pd"] = {**t["pd"], **pd}
        if stand_pose is not None:
            t["stand_pose"] = stand_pose
        return t
    return make


#: controller name -> a function giving its template (a fresh dict each call)
CONTROLLERS: dict[str, Callable[[], Template]] = {
    "open-loop": _with(_starter, "open-loop"),
    "heading-hold": _with(_training, "heading-hold"),
    "p-nolead": _with(_starter, "p-nolead", pd={"lead_cycles": 0.0, "predict_cycles": 0.0}),
    "p-lead1": _with(_starter, "p-lead1", pd={"lead_cycles": 1.0}),
    "own-pose": _with(_starter, "own-pose", pd={"lead_cycles": 1.0}, stand_pose="offsets"),
}
DEFAULT_CONTROLLER = "open-loop"


def controller_template(name: str) -> Template:
    """The template of controller ``name``; ``ValueError`` naming the known ones otherwise."""
    try:
        make = CONTROLLERS[name]
    except KeyError:
        raise ValueError(f"unknown controller {name!r}; choose one of {', '.join(CONTROLLERS)}") from None
    return make()
