"""The container files, checked without a container engine: they parse, every path they copy
exists, and every entry point they call exists and prints its help."""

from __future__ import annotations

import shlex
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

from agent.cli import main as tfswalk

ROOT = Path(__file__).resolve().parent.parent
DOCKERFILE = ROOT / "docker" / "Dockerfile"
COMPOSE = ROOT / "docker" / "compose.yaml"
KNOWN_INSTRUCTIONS = {"FROM", "WORKDIR", "COPY", "RUN", "ENV", "USER", "EXPOSE", "ENTRYPOINT", "CMD", "ARG", "LABEL"}


def _instructions() -> list[tuple[str, str]]:
    """(INSTRUCTION, arguments) of the Dockerfile, continuation lines joined."""
    out: list[tuple[str, str]] = []
    pending = ""
    for raw in DOCKERFILE.read_text().splitlines():
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if line.endswith("\\"):
            pending += line[:-1] + " "
            continue
        line = pending + line
        pending = ""
        word, _, rest = line.partition(" ")
        out.append((word.upper(), rest.strip()))
    assert not pending, "the Dockerfile ends inside a continued line"
    return out


def test_the_dockerfile_uses_only_known_instructions_and_two_stages() -> None:
    ins = _instructions()
    assert {w for w, _ in ins} <= KNOWN_INSTRUCTIONS
    froms = [a for w, a in ins if w == "FROM"]
    assert len(froms) == 2 and all("python:3.11-slim" in f for f in froms)


def test_every_path_the_dockerfile_copies_from_the_build_context_exists() -> None:
    for word, args in _instructions():
        if word != "COPY" or args.startswith("--from"):
            continue
        *sources, _dest = shlex.split(args)
        for src in sources:
            assert (ROOT / src).exists(), f"COPY source {src} is missing"


def test_the_final_image_runs_as_a_non_root_user_with_tfswalk_as_entry_point() -> None:
    ins = _instructions()
    final = ins[max(i for i, (w, _) in enumerate(ins) if w == "FROM"):]
    users = [a for w, a in final if w == "USER"]
    assert users and users[-1] not in ("root", "0")
    entry = [a for w, a in final if w == "ENTRYPOINT"]
    assert entry and '"tfswalk"' in entry[-1]
    assert not any(w == "RUN" and ("apt-get install" in a or "gcc" in a) for w, a in final), "build tools in image"


def test_the_compose_file_parses_and_its_build_context_exists() -> None:
    spec = yaml.safe_load(COMPOSE.read_text())
    services = spec["services"]
    assert {"stub1", "stub2", "trainer"} <= set(services)
    build = services["stub1"]["build"]
    assert (COMPOSE.parent / build["context"] / build["dockerfile"]).resolve() == DOCKERFILE


def _compose_commands() -> list[list[str]]:
    spec = yaml.safe_load(COMPOSE.read_text())
    return [s["command"] for s in spec["services"].values() if "command" in s]


@pytest.mark.parametrize("command", _compose_commands(), ids=lambda c: " ".join(c[:2]))
def test_every_command_the_compose_file_runs_exists_and_prints_help(command: list[str]) -> None:
    result = CliRunner().invoke(tfswalk, [command[0], "--help"])
    assert result.exit_code == 0, result.output
    assert "Usage:" in result.output


@pytest.mark.parametrize("command", _compose_commands(), ids=lambda c: " ".join(c[:2]))
def test_every_option_the_compose_file_passes_is_accepted(command: list[str]) -> None:
    help_text = CliRunner().invoke(tfswalk, [command[0], "--help"]).output
    for arg in command[1:]:
        if arg.startswith("--"):
            assert arg in help_text, f"{command[0]} has no option {arg}"


def test_the_image_default_command_prints_help() -> None:
    result = CliRunner().invoke(tfswalk, ["--help"])
    assert result.exit_code == 0 and "train" in result.output and "stub" in result.output
