"""The in-process trial engine of the trainer's own stubs: a worker's trials without a server process.

``InProcessSession`` has the interface of :class:`trainer.engines.session.TrialSession` that workers use
(``evaluate(genes, jitter)``, ``use_physics(variant)``, ``restart()``, ``close()``, ``spec``) and
walks each trial with :class:`trainer.engines.inprocess.InProcessTrial`: the same NaoWorld, walk behaviour,
start, one-cycle delay and judge as the socket trial on the trainer's own stub, bit for bit
(``tests/trainer/test_inprocess.py``, ``tests/trainer/test_inprocess_session.py``), without the sockets, the
perception text and the monitor frames. ``tfswalk train`` uses it for its own stubs by default
(``--engine socket`` walks over sockets; given servers always do).

The own stub's settings (``WorkerSpec.stub``, a :class:`server_stub.config.StubSettings`) give the
world's MuJoCo step and physics; See is never sent here (a walk never looks).
"""

from __future__ import annotations

from agent.gait.gait_file import Gait, gait_from_dict
from server_stub.physics.params import parse_physics_overrides, physics_variant_items
from trainer.engines.inprocess import InProcessTrial
from trainer.trials.fitness import TrialResult
from trainer.workers.worker_spec import ENGINES, WorkerSpec

__all__ = ["ENGINES", "InProcessSession"]


class InProcessSession:
    """A worker's trials in its own process (see the module docstring)."""

    def __init__(self, spec: WorkerSpec) -> None:
        if spec.server is not None:
            raise ValueError("the in-process engine walks the trainer's own stubs, not a given server")
        if spec.stub.extra_args:
            raise ValueError(f"stub options {' '.join(spec.stub.extra_args)} have no in-process equivalent "
                             "(use --engine socket)")
        self.spec = spec
        self.template: Gait = gait_from_dict(spec.gait_template, where="gait template")
        self._substep_s, self._base_physics = spec.stub.substep_s, spec.stub.physics
        self._physics: tuple[str, ...] = ()
        self._trial: InProcessTrial | None = None
        self.trials_run = 0

    def _trial_engine(self) -> InProcessTrial:
        if self._trial is None:
            params = parse_physics_overrides(self._base_physics + self._physics)
            self._trial = InProcessTrial(self.template, self.spec.trial, robot_type=self.spec.robot_type,
                                         substep_s=self._substep_s, physics=params, perceive_feet=False)
        return self._trial

    def use_physics(self, variant: str) -> None:
        """Walk the next trials under the stub physics ``variant`` (``"K=V;K=V"``, "" = the calibrated model)."""
        items = physics_variant_items(variant)
        if items != self._physics:
            self._physics = items
            self._trial = None

    def evaluate(self, genes: tuple[float, ...] | list[float],
                 jitter: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> TrialResult:
        """Walk ``genes`` from the (jittered) start; the judged result, as the socket trial gives it."""
        result = self._trial_engine().evaluate(genes, jitter)
        self.trials_run += 1
        return result

    def restart(self) -> None:
        """Throw the world away (a failed trial); the next trial builds a new one."""
        self._trial = None

    def recover(self, exc: BaseException) -> str:
        """After a failed trial: :meth:`restart`; what happened and what was done, in words."""
        self.restart()
        return f"{str(exc) or type(exc).__name__}; building a new world"

    def close(self) -> None:
        self._trial = None
