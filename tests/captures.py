"""The real rcssserver3d 0.7.3 traffic in tests/fixtures/, read one way for every test."""

from __future__ import annotations

from pathlib import Path

FIXTURES = Path(__file__).resolve().parent / "fixtures"


def monitor_stream() -> list[tuple[int, str]]:
    """(index since the monitor connected, raw frame) of tests/fixtures/monitor_stream.txt."""
    out = []
    for line in (FIXTURES / "monitor_stream.txt").read_text().splitlines():
        if "\t" in line:
            idx, frame = line.split("\t", 1)
            out.append((int(idx), frame))
    return out


def monitor_frames() -> dict[int, str]:
    """The captured monitor frames by index."""
    return dict(monitor_stream())
