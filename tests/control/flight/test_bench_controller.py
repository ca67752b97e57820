"""`swarmctl bench controller` on its smallest case, end to end (its three processes): the JSON
has the issue's keys and values that make sense. Speed is the bench's business, not this test's."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from swarmctl.bench.controller import KEYS, bench_mission

pytestmark = [pytest.mark.slow, pytest.mark.timeout(420)]


def test_bench_controller_prints_the_cases_json_with_sane_values():
    root = Path(__file__).resolve().parents[3]
    done = subprocess.run([sys.executable, "-m", "swarmctl", "bench", "controller", "--uavs", "3", "--rounds", "2",
                           "--speed-factor", "4", "--uavs-per-mavsdk", "2", "--json"],
                          capture_output=True, text=True, cwd=root, timeout=400)
    assert done.returncode == 0, done.stderr[-2000:]
    (case,) = json.loads(done.stdout)["cases"]
    assert list(case)[:len(KEYS)] == list(KEYS) and "error" not in case
    assert case["uavs"] == 3 and case["rounds"] == 2 and case["gotos"] >= 6
    assert case["mavsdk_instances"] == 2  # uav1 on one, uav2 and uav3 on the other (--uavs-per-mavsdk 2)
    assert 0 < case["dispatch_ms_median"] < 60_000
    # one round trip a goto (the vehicles hold after take-off and after each DO_REPOSITION, as
    # PX4 does), and the split at the guards in the order a goto goes
    assert 1.0 <= case["commands_per_goto"] < 2.0
    assert len(case["gotos_refused_why"]) == min(10, case["gotos_refused"])  # each with its reason
    # MAVSDK hears an ack only through the guard, so the guard answers every accepted goto first
    assert case["answered_at_guard"] >= case["gotos"] - case["gotos_refused"]
    split = [case[f"dispatch_last_{k}_ms_median"] for k in ("called", "out", "acked", "returned")]
    assert split == sorted(split) and abs(split[-1] - case["dispatch_ms_median"]) <= 0.2
    # each round's own dispatch and split, in the same order
    assert len(case["dispatch_ms_rounds"]) == len(case["dispatch_split_rounds"]) >= 2
    assert all(row == sorted(row) and row[-1] == d
               for row, d in zip(case["dispatch_split_rounds"], case["dispatch_ms_rounds"], strict=True))
    assert 0 <= case["loop_lag_ms_p99"] <= case["loop_lag_ms_max"] < 60_000
    # MAVSDK's 3 s without HEARTBEAT, then the shell's 2 s grace, less up to a heartbeat period
    assert 2.0 <= case["link_loss_detect_s"] <= 30.0
    assert 0 < case["cpu_pct"] < 200 and 0 < case["cpu_pct_idle"] < 200
    assert 10 < case["rss_mb"] < 4000
    assert 1 < case["machine_ms_before"] < 60_000 and 1 < case["machine_ms_after"] < 60_000
    assert 5 <= case["telemetry_hz_min"] <= 15  # the 10 Hz position the controller asks for
    assert case["dropped_callbacks"] == 0 and case["false_verdicts"] == 0
    assert case["reference_systems"] == 3 and case["reference_cpu_pct_idle"] > 0


def test_bench_mission_is_a_valid_mission_for_every_size():
    from swarmctl.mission import parse_mission

    for n in (1, 5, 100, 250):
        m = parse_mission(bench_mission(n, 20000, 1.0), "bench.yaml")
        assert len(m.uavs) == n and m.uavs[-1].url == f"udpin://127.0.0.1:{20000 + n - 1}"


def test_stub_shares_split_the_fleet_into_consecutive_runs_that_cover_it_once():
    from swarmctl.bench.controller_case import stub_share

    ids = [f"uav{i + 1}" for i in range(250)]
    shares = [stub_share(ids, i, 3) for i in range(3)]
    assert [len(s) for s in shares] == [84, 83, 83]
    assert sum(shares, []) == ids and shares[-1][-1] == "uav250"  # the last stub serves the cut UAV
