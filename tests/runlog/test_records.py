"""records.py builds every log line for both the simulator and flight, in the format of old."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from swarmctl.mission import load_mission
from swarmctl.runlog import RunLog, read_log
from swarmctl.runlog.records import counts_record, flight_summary_record, sim_summary_record, visit_stats
from swarmctl.sim import simulate
from swarmctl.sim.run import JSON_KEYS, PATROL_KEYS
from swarmctl.world import build_world

DEMO = Path(__file__).resolve().parents[2] / "missions" / "demo.yaml"


def test_visit_stats_over_the_target_nodes_only():
    counts = np.array([9, 1, 2, 4], dtype=np.int64)
    mask = np.array([False, True, True, True])
    assert visit_stats(counts, mask) == (4, 2.3333)
    assert visit_stats(counts, np.zeros(4, dtype=bool)) == (0, 0.0)
    assert counts_record(counts) == {"0": 9, "1": 1, "2": 2, "3": 4}


@dataclass(frozen=True)
class _Outcome:
    reason: str = "covered"
    rounds: int = 12
    covered: bool = True
    max_visits: int = 3
    avg_visits: float = 1.25
    t_s: float = 123.45678
    landed: tuple[str, ...] = ("a", "b")
    not_landed: tuple[str, ...] = ()
    lost: tuple[str, ...] = ("c",)
    records_lost: tuple[str, ...] = ()  # the key appears only when something was lost


def test_flight_summary_keys_order_and_rounding():
    rec = flight_summary_record(_Outcome(), lower_bound=7, counts=np.array([0, 2, 1]))
    assert json.dumps(rec, separators=(",", ":")) == (
        '{"type":"summary","reason":"covered","rounds":12,"covered":true,"max_visits":3,"avg_visits":1.25,'
        '"t_s":123.457,"landed":["a","b"],"not_landed":[],"lost":["c"],"lower_bound":7,'
        '"counts":{"0":0,"1":2,"2":1}}')


def test_sim_summary_is_the_result_row_then_fallbacks_and_counts(tmp_path):
    world = build_world(load_mission(DEMO))
    with RunLog(tmp_path / "s.jsonl") as log:
        result = simulate(world, log=log)
    summary = list(read_log(tmp_path / "s.jsonl"))[-1]
    assert list(summary) == ["type", *JSON_KEYS, "solver_fallbacks", "counts", "flight_distance_m", "detour_m",
                             *PATROL_KEYS]
    assert summary == sim_summary_record(result.row(), result.solver_fallbacks, np.array(result.counts), {
        "flight_distance_m": result.flight_distance_m, "detour_m": result.detour_m, **result.patrol_extra()})
    assert (summary["max_visits"], summary["avg_visits"]) == (result.max_visits, result.avg_visits)
