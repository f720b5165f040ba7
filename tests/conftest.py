"""Fixtures shared by the test folders (``agent/``, ``server_stub/``, ``trainer/``, ``integration/``).

The helper modules beside this file (``captures``, ``interrupts``, ``stub_client``,
``stub_fake_world``) are importable from every folder: pytest puts this file's folder on
``sys.path``. Real-server tests skip without an rcssserver3d (``$RCSSSERVER3D`` or ``PATH``).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from server_stub.launcher import StubProcess

#: the repository's root folder
REPO_ROOT = Path(__file__).resolve().parents[1]

#: ``tfswalk stub`` options of a quiet stub: no See perceptor and no vision noise (what the trainer's
#: own stubs run with; perception without See is cheaper and the same for a walk)
QUIET_STUB_ARGS = ("--no-vision-noise", "--no-vision")


@pytest.fixture
def repo_root() -> Path:
    """The repository's root folder (gaits/, docs/, bench/)."""
    return REPO_ROOT


@pytest.fixture
def quiet_stub() -> Iterator[StubProcess]:
    """A ``tfswalk stub`` process of its own with :data:`QUIET_STUB_ARGS`, stopped after the test."""
    with StubProcess.start(extra_args=QUIET_STUB_ARGS) as stub:
        yield stub
