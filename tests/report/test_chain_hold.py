"""report.chain_hold: the relay chain judged between the radios' real positions, from a log alone."""

from __future__ import annotations

from pathlib import Path

from swarmctl.report.chain_hold import chain_hold
from swarmctl.runlog.reader import Run


def run(master_x_m: float, relay: bool = False) -> Run:
    header = {"nodes": [[0, 0.0, 0.0], [1, 5.0, 0.0]], "edges": [], "base": 0, "uavs": ["a", "b"],
              "radio_range_m": 18.0, "base_antenna_m": 9.0}
    r = Run(Path("x.jsonl"), header)
    r.rounds = [{"round": 1, "t_s": 10.0, "arrived_t_s": 11.0, "master": "a"},
                {"round": 2, "t_s": 20.0, "arrived_t_s": None, "master": "a"}]  # never arrived: not judged
    for t in (9.5, 10.0, 10.5, 11.0, 11.5, 20.0):
        r.samples.append({"t_s": t, "uav": "a", "x_m": master_x_m, "y_m": 0.0, "alt_m": 18.0})
        if relay:
            r.samples.append({"t_s": t, "uav": "b", "x_m": master_x_m / 2, "y_m": 0.0, "alt_m": 12.0})
    return r


def test_in_range_in_3d() -> None:
    hold = chain_hold(run(12.0))  # 15 m from the 9 m mast to the 18 m layer
    assert hold is not None and (hold.looks, hold.joined_3d, hold.joined_plane) == (3, 3, 3)


def test_in_range_on_the_plane_only() -> None:
    hold = chain_hold(run(17.0))  # 17 m on the map, 19.2 m in the air
    assert hold is not None and (hold.looks, hold.joined_3d, hold.joined_plane) == (3, 0, 3)
    assert hold.fraction_3d == 0.0 and hold.fraction_plane == 1.0


def test_a_relay_joins_the_far_master() -> None:
    hold = chain_hold(run(30.0, relay=True))  # 15.1 m to the relay, 15.2 m on to the master
    assert hold is not None and hold.joined_3d == hold.looks == 3


def test_a_simulated_log_has_no_radios() -> None:
    r = run(12.0)
    del r.header["radio_range_m"]
    assert chain_hold(r) is None
