"""Cost of a monitor delta frame, a full state and a See call with one moving robot (prints numbers).

Run: python bench/bench_monitor_vision.py
"""

from __future__ import annotations

import time

import numpy as np

from server_stub.network.monitor_port import MonitorPort
from server_stub.perception.vision import VisionSensor
from server_stub.physics.world import NaoWorld
from server_stub.rules.game_state import StubGameState


class _Rec:
    agent_id, robot_type, unum, team_side, team_name, killed, connected_order = 0, 0, 1, "left", "Bench", False, 0

    def __init__(self, rid: int) -> None:
        self.robot_id = rid


class _Server:
    def __init__(self) -> None:
        self.world = NaoWorld()
        self.rec = _Rec(self.world.add_robot(0, (-3.0, 0.0, 0.4), yaw_deg=-90.0))
        self.agents = [self.rec]
        self.game = StubGameState()
        self.structure_version = 0


def main() -> None:
    server = _Server()
    mp = MonitorPort(server, "127.0.0.1", 0)
    w, rid = server.world, server.rec.robot_id
    n, delta_s, full_s, see_s = 300, 0.0, 0.0, 0.0
    sensor = VisionSensor(w, np.random.default_rng(0), noise=True)
    mp._sync_structure()
    mp._full_frame(update_cache=True)
    sizes = []
    for i in range(n):
        # Every body part moves more than the 0.005 threshold between monitor frames (worst case of a
        # walk): the robot is moved 2 cm and turned 1 deg per frame (physics is not stepped here).
        w.place_robot(rid, (-3.0 + 0.02 * i, 0.0, 0.38), yaw_deg=-90.0 + i)
        t0 = time.perf_counter()
        frame = mp._delta_frame()
        t1 = time.perf_counter()
        mp._full_frame(update_cache=False)
        t2 = time.perf_counter()
        sensor.see(server, server.rec)
        t3 = time.perf_counter()
        delta_s += t1 - t0
        full_s += t2 - t1
        see_s += t3 - t2
        sizes.append(len(frame))
    t0 = time.perf_counter()
    for _ in range(n):
        w.body_poses(rid)
    poses_s = time.perf_counter() - t0
    mp.close()
    print(f"delta frame (incl. body_poses): {delta_s / n * 1e6:.1f} us, mean size {np.mean(sizes):.0f} B")
    print(f"full state:                     {full_s / n * 1e6:.1f} us")
    print(f"See call:                       {see_s / n * 1e6:.1f} us")
    print(f"world.body_poses alone:         {poses_s / n * 1e6:.1f} us")


if __name__ == "__main__":
    main()
