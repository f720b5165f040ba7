"""The one-way import rule of docs/ARCHITECTURE.md: agent <- server_stub <- trainer.

``agent`` (the protocol library and the agent) imports neither of the others; ``server_stub``
imports ``agent`` but never ``trainer``. Checked on the source (every import statement, also
those inside functions), so a lazy import cannot hide a cycle. ``agent/cli.py`` names the other
packages' commands only as strings (loaded by name), which this check allows.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
FORBIDDEN = {"agent": ("server_stub", "trainer"), "server_stub": ("trainer",)}


def _imports(path: Path) -> list[tuple[int, str]]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.append((node.lineno, node.module))
    return out


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_imports_flow_one_way(package: str) -> None:
    bad = []
    for path in sorted((ROOT / package).rglob("*.py")):
        for line, module in _imports(path):
            top = module.split(".")[0]
            if top in FORBIDDEN[package]:
                bad.append(f"{path.relative_to(ROOT)}:{line} imports {module}")
    assert not bad, "imports against the layering agent <- server_stub <- trainer:\n" + "\n".join(bad)
