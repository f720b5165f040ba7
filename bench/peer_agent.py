"""A team's own agent on the stub and on the real rcssserver3d: FC Portugal's public player, side by side.

    python bench/peer_agent.py (--fcp DIR | --ut DIR) [--runs N] [--unum U ...] [--distance D ...] [--no-real]
                               [--duel-s S] [--json OUT]

``--fcp DIR``: a folder prepared by ``../shared/tools/peers/fcp.sh setup SOURCE DIR``; ``--ut DIR``: the
UT Austin Villa base code built in DIR (``bench/peers/build_utaustinvilla.sh``). Neither is a
dependency or installed by the project; this is a development bench, not a test.
Each run starts a fresh server (a ``tfswalk stub`` process, or the rcssserver3d of
``$RCSSSERVER3D``, both in sync mode), one FCPCodebase player (its unum picks the robot type:
1 -> 0, 2-4 -> 1, 5 -> 2, 6-8 -> 3, 9-11 -> 4), and reads the monitor stream:

* ``approach``: the player moved to (-D, 0) facing the ball on the centre spot, PlayOn: the time
  until the ball first moves (s), the torso's mean speed until then (m/s), and its first kick
  within 8 s of that touch (the ball faster than 1.2 m/s: a dribble's pushes are slower): the
  ball's speed then (m/s) and how far it went in the next 3 s (m);
* ``duel``: a ``--duel-s`` 1-vs-0 from (-3, 0) toward the right goal: goals, the ball's largest x
  (m); after a goal the ball is put back on the centre spot and play goes on;
* in both, falls (torso below 0.25 m) and get-ups (back above 0.32 m) per minute of game time.

It prints one table row per (server, unum, figure) with the mean over the runs and the spread,
and the ratio stub / real where both ran.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import statistics
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agent.field import BALL_RADIUS_M  # noqa: E402
from agent.protocol.trainer_commands import ball_command, play_mode_command  # noqa: E402
from server_stub.launcher import StubProcess  # noqa: E402
from trainer.engines.monitor_client import MonitorClient, MonitorSnapshot  # noqa: E402

FCP_SH = Path(__file__).resolve().parents[2] / "shared" / "tools" / "peers" / "fcp.sh"
TEAM = "FCPortugal"
FALL_Z_M, UP_Z_M = 0.25, 0.32
#: game seconds an approach may take before it counts as not reached
APPROACH_LIMIT_S = 60.0
#: a kick: the ball faster than this between two frames (m/s), within this long after the first touch (s)
KICK_SPEED_M_S = 1.2
KICK_WINDOW_S = 8.0


def robot_type_of_unum(unum: int) -> int:
    """FCPCodebase's choice of robot type by uniform number."""
    return 0 if unum == 1 else 1 if unum <= 4 else 2 if unum == 5 else 3 if unum <= 8 else 4


@dataclass
class Track:
    """What the monitor showed of one player and the ball (game time s, positions m)."""

    t_s: list[float] = field(default_factory=list)
    torso: list[tuple[float, float, float]] = field(default_factory=list)
    ball: list[tuple[float, float, float]] = field(default_factory=list)
    goals: int = 0

    def add(self, snap: MonitorSnapshot, unum: int) -> None:
        pose = snap.agents.get(("Left", unum))
        if pose is None or snap.ball_pos_m is None:
            return
        self.t_s.append(snap.game_time_s)
        self.torso.append(pose.pos_m)
        self.ball.append(snap.ball_pos_m)

    def falls_and_getups(self) -> tuple[int, int]:
        falls = getups = 0
        down = False
        for _, _, z in self.torso:
            if not down and z < FALL_Z_M:
                down, falls = True, falls + 1
            elif down and z > UP_Z_M:
                down, getups = False, getups + 1
        return falls, getups

    def minutes(self) -> float:
        return max(1e-9, (self.t_s[-1] - self.t_s[0]) / 60.0) if self.t_s else 1e-9


class Player:
    """One peer agent process (FCPCodebase or UT Austin Villa's base code), stopped by its own handle."""

    def __init__(self, agent: str, agent_dir: str, agent_port: int, monitor_port: int, unum: int,
                 log_path: Path) -> None:
        self._log = open(log_path, "wb")  # noqa: SIM115 - closed in stop()
        env = dict(os.environ)
        if agent == "fcp":
            cmd = ["bash", str(FCP_SH), "run", agent_dir, str(agent_port), str(monitor_port), str(unum), TEAM]
            cwd = None
        else:  # UT Austin Villa base code, built in agent_dir (agentspark); its unum picks no type
            rtype = robot_type_of_unum(unum)
            cmd = ["./agentspark", "--host=127.0.0.1", "--port", str(agent_port), "--team", TEAM, "--unum",
                   str(unum), "--type", str(rtype), "--paramsfile", "paramfiles/defaultParams.txt",
                   "--paramsfile", f"paramfiles/defaultParams_t{rtype}.txt"]
            cwd = agent_dir
            env["LD_LIBRARY_PATH"] = f"{agent_dir}/libs:{env.get('LD_LIBRARY_PATH', '')}"
        self.proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdin=subprocess.DEVNULL, stdout=self._log,
                                     stderr=subprocess.STDOUT, start_new_session=True)

    def stop(self) -> None:
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGINT)  # its own session: the player and nothing else
            try:
                self.proc.wait(5.0)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(5.0)
        self._log.close()


#: ``tfswalk stub`` options of the stub side: its referee on, as the real server's rules are (the trial
#: rules neutralise half time, fouls and the standing limits, but goals and the ball leaving the field
#: are judged), plus ``--stub-physics KEY=VALUE`` settings
STUB_ARGS: list[str] = ["--referee"]


def _start_server(kind: str) -> Any:
    if kind == "real":
        from trainer.engines.rcssserver3d import RealServer

        return RealServer.start(mode="sync", rules="trial")
    return StubProcess.start(extra_args=["--sync", *STUB_ARGS])


def _follow(mon: MonitorClient, unum: int, until_game_s: float, track: Track, stop: Any = None,
            wall_limit_s: float = 600.0) -> None:
    """Read frames into ``track`` until the game time passes ``until_game_s`` (or ``stop(track)``)."""
    deadline = time.monotonic() + wall_limit_s
    while time.monotonic() < deadline:
        mon.poll(0.5)
        for snap in mon.pop_snapshots():
            track.add(snap, unum)
            if snap.play_mode is not None and snap.play_mode.startswith("Goal"):
                track.goals += 1
                mon.send_commands([play_mode_command("PlayOn"), ball_command((0.0, 0.0, BALL_RADIUS_M), (0, 0, 0))])
            if snap.game_time_s >= until_game_s or (stop is not None and stop(track)):
                return
    raise TimeoutError(f"game time did not reach {until_game_s} s within {wall_limit_s} s of wall time")


def _set_up(mon: MonitorClient, unum: int, x_m: float) -> None:
    """Wait for the player, then PlayOn with the ball on the centre spot and the player moved to
    (x, 0) facing +x (in BeforeKickOff FCPCodebase beams itself back to its formation place)."""
    mon.wait_agent(unum, "Left", timeout_frames=10_000, timeout_s=60.0)
    mon.send_commands([play_mode_command("PlayOn"), ball_command((0.0, 0.0, BALL_RADIUS_M), (0, 0, 0))])
    mon.place_agent(unum, "Left", x_m, 0.0, 0.35, 0.0, tol_m=0.2, tol_deg=20.0, attempts=5, timeout_frames=100)
    mon.send_commands([ball_command((0.0, 0.0, BALL_RADIUS_M), (0, 0, 0)), "(time 0)"])
    mon.pop_snapshots()


def first_kick(track: Track) -> tuple[float, float]:
    """The first kick in ``track``: the first frame where the ball moves faster than
    ``KICK_SPEED_M_S`` within ``KICK_WINDOW_S`` (a dribble's pushes are slower): its speed (m/s) and
    how far the ball went in the 3 s from there (m); NaN, NaN if the player did not kick."""
    t, b = track.t_s, track.ball
    for i in range(1, len(b)):
        if t[i] - t[0] > KICK_WINDOW_S:
            break
        dt = t[i] - t[i - 1]
        if dt <= 0:
            continue
        v = math.dist(b[i][:2], b[i - 1][:2]) / dt
        if v > KICK_SPEED_M_S:
            start = b[i - 1]
            rest = [p for tt, p in zip(t[i:], b[i:], strict=True) if tt - t[i - 1] <= 3.0]
            return v, max(math.dist(p[:2], start[:2]) for p in rest)
    return math.nan, math.nan


def run_approach(kind: str, agent: tuple[str, str], unum: int, distance_m: float, work: Path) -> dict[str, float]:
    with _start_server(kind) as server:
        player = Player(*agent, server.agent_port, server.monitor_port, unum, work / f"{agent[0]}-{kind}-{unum}.log")
        try:
            with MonitorClient(server.host, server.monitor_port, timeout_s=30.0) as mon:
                _set_up(mon, unum, -distance_m)
                track = Track()

                def moved(tr: Track) -> bool:
                    return bool(tr.ball) and math.dist(tr.ball[-1][:2], (0.0, 0.0)) > 0.1

                _follow(mon, unum, APPROACH_LIMIT_S, track, stop=moved)
                reached = moved(track)
                t_touch = track.t_s[-1] if reached else math.nan
                start = track.torso[0] if track.torso else (math.nan,) * 3
                end = track.torso[-1] if track.torso else (math.nan,) * 3
                speed = math.dist(start[:2], end[:2]) / t_touch if reached and t_touch > 0 else math.nan
                after = Track()
                if reached:
                    _follow(mon, unum, t_touch + KICK_WINDOW_S + 3.0, after)
                launch, travel = first_kick(after)
                falls, getups = track.falls_and_getups()
                return {"time_to_ball_s": t_touch, "speed_m_s": speed, "kick_speed_m_s": launch,
                        "kick_travel_m": travel,
                        "falls_per_min": falls / track.minutes(), "getups_per_min": getups / track.minutes()}
        finally:
            player.stop()


def run_duel(kind: str, agent: tuple[str, str], unum: int, duration_s: float, work: Path) -> dict[str, float]:
    with _start_server(kind) as server:
        player = Player(*agent, server.agent_port, server.monitor_port, unum,
                        work / f"{agent[0]}-duel-{kind}-{unum}.log")
        try:
            with MonitorClient(server.host, server.monitor_port, timeout_s=30.0) as mon:
                _set_up(mon, unum, -3.0)
                track = Track()
                _follow(mon, unum, duration_s, track)
                falls, getups = track.falls_and_getups()
                return {"goals": float(track.goals), "ball_max_x_m": max(b[0] for b in track.ball),
                        "falls_per_min": falls / track.minutes(), "getups_per_min": getups / track.minutes()}
        finally:
            player.stop()


def _summary(rows: list[dict[str, float]]) -> dict[str, tuple[float, float]]:
    out: dict[str, tuple[float, float]] = {}
    for key in rows[0]:
        vals = [r[key] for r in rows if not math.isnan(r[key])]
        out[key] = (statistics.fmean(vals) if vals else math.nan, statistics.pstdev(vals) if len(vals) > 1 else 0.0)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fcp", help="folder made by fcp.sh setup (FC Portugal's player)")
    ap.add_argument("--ut", help="a built UT Austin Villa base code folder (its agentspark binary)")
    ap.add_argument("--runs", type=int, default=2)
    ap.add_argument("--unum", type=int, action="append", help="uniform numbers (default 1)")
    ap.add_argument("--distance", type=float, action="append", help="approach distances, m (default 5 10 15)")
    ap.add_argument("--duel-s", type=float, default=120.0, help="game seconds of the 1-vs-0 (0: none)")
    ap.add_argument("--no-real", action="store_true")
    ap.add_argument("--stub-physics", action="append", default=[], metavar="KEY=VALUE",
                    help="a physics setting of the stub (tfswalk stub --physics)")
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--work", type=Path, default=Path("runs/peer"))
    args = ap.parse_args(argv)
    if (args.fcp is None) == (args.ut is None):
        ap.error("give one peer agent: --fcp DIR or --ut DIR")
    if args.fcp is not None and not (Path(args.fcp) / "FCPCodebase").is_dir():
        ap.error(f"{args.fcp}: no FCPCodebase there (prepare it with {FCP_SH} setup SOURCE DIR)")
    if args.ut is not None and not (Path(args.ut) / "agentspark").is_file():
        ap.error(f"{args.ut}: no agentspark binary there (build the UT Austin Villa base code with cmake . && make)")
    agent = ("fcp", args.fcp) if args.fcp is not None else ("ut", str(Path(args.ut).resolve()))
    args.work.mkdir(parents=True, exist_ok=True)
    for item in args.stub_physics:
        STUB_ARGS.extend(["--physics", item])
    kinds = ["stub"] + ([] if args.no_real else ["real"])
    results: dict[str, Any] = {}
    for unum in args.unum or [1]:
        for d in args.distance or [5.0, 10.0, 15.0]:
            for kind in kinds:
                rows = [run_approach(kind, agent, unum, d, args.work) for _ in range(args.runs)]
                results[f"approach {d:g} m|{kind}|{unum}"] = {"runs": rows, "summary": _summary(rows)}
                print(f"approach {d:4.1f} m  {kind:4s} unum {unum} (type {robot_type_of_unum(unum)}): "
                      + "  ".join(f"{k} {m:.2f}±{s:.2f}" for k, (m, s) in _summary(rows).items()), flush=True)
        if args.duel_s > 0:
            for kind in kinds:
                rows = [run_duel(kind, agent, unum, args.duel_s, args.work) for _ in range(args.runs)]
                results[f"duel {args.duel_s:g} s|{kind}|{unum}"] = {"runs": rows, "summary": _summary(rows)}
                print(f"duel {args.duel_s:g} s  {kind:4s} unum {unum}: "
                      + "  ".join(f"{k} {m:.2f}±{s:.2f}" for k, (m, s) in _summary(rows).items()), flush=True)
    if len(kinds) == 2:
        print("\nstub / real (means):")
        for key, res in results.items():
            name, kind, unum = key.split("|")
            if kind != "stub" or f"{name}|real|{unum}" not in results:
                continue
            real = results[f"{name}|real|{unum}"]["summary"]
            ratios = {k: (m / real[k][0] if real[k][0] else math.nan) for k, (m, _) in res["summary"].items()}
            print(f"  {name} unum {unum}: " + "  ".join(f"{k} {v:.2f}" for k, v in ratios.items()))
    if args.json is not None:
        args.json.write_text(json.dumps(results, indent=1, default=lambda o: asdict(o)) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
