"""A patrol through the real Swarm shell against fake vehicles (issue #13): it does not stop at
coverage, ends at its duration with exit 0, and its log carries the idleness series and figures.
Its twin over MAVSDK and the stub is tests/control/flight/test_patrol_flight.py."""

from __future__ import annotations

from pathlib import Path

import pytest

from swarmctl.cli.run import exit_code

from .fakeflight import run_fake
from .harness import make_mission

pytestmark = pytest.mark.timeout(120)


async def test_a_patrol_flies_past_coverage_to_its_duration_and_exits_0(tmp_path: Path) -> None:
    m = make_mission(3, ports=[20301, 20302, 20303],
                     coverage={"beta": 1.0, "mode": "patrol", "duration_s": 300, "revisit_s": 60})
    ff = await run_fake(m, tmp_path)
    s = ff.summary
    assert s is not None and s.reason == "time_limit" and s.patrol and s.t_s >= 300
    assert int(exit_code(s, interrupted=False)) == 0
    rounds = ff.records("round")
    summary = ff.records("summary")[0]
    assert s.covered and len(rounds) > 2 * summary["lower_bound"]  # it went on after covering
    assert all(r["idleness_max_s"] >= 0 for r in rounds) and all("battery" in r for r in rounds)
    assert summary["mode"] == "patrol" and summary["steady_from_s"] is not None
    assert 0 < summary["revisit_ok_fraction"] <= 1 and summary["idleness_max_s"] > 0
    # the worst idleness from the log's own visits and arrival times, from the steady state on
    last: dict[int, float] = {}
    worst = 0.0
    for r in rounds:
        for n in r["visits"]:
            if n in last and r["round"] >= summary["steady_from_round"]:
                worst = max(worst, r["arrived_t_s"] - last[n])
            last[n] = r["arrived_t_s"]
    # the summary counts visits at the commit, a moment after the last arrival of the round
    assert summary["idleness_max_s"] == pytest.approx(worst, abs=1.0), (summary["idleness_max_s"], worst)


async def test_a_visits_run_with_a_duration_stops_there_uncovered(tmp_path: Path) -> None:
    m = make_mission(2, ports=[20311, 20312], coverage={"beta": 1.0, "min_visits": 50, "duration_s": 60})
    ff = await run_fake(m, tmp_path)
    s = ff.summary
    assert s is not None and s.reason == "time_limit" and not s.covered and not s.patrol
    assert int(exit_code(s, interrupted=False)) == 3


async def test_with_everyone_at_the_base_for_a_long_swap_the_patrol_waits_and_flies_on(tmp_path: Path) -> None:
    """Issue 27: every battery low in the same round sends the whole fleet home; their swap
    (emulated: the battery reads full 300 s after the leave) is longer than NO_UAV_GIVE_UP_S,
    which used to end the run no_uav. Now it waits, says so once, and patrols to its time."""
    from swarmctl.control.decide.loop import NO_UAV_GIVE_UP_S

    m = make_mission(3, ports=[20321, 20322, 20323],
                     coverage={"beta": 1.0, "mode": "patrol", "duration_s": 900, "revisit_s": 60},
                     fleet={"endurance_s": 1200.0, "swap_s": 300.0})

    async def script(ff) -> None:
        await ff.rounds_done(3)
        for u in ff.mission.uav_ids:
            ff.link(u).battery_percent = 20.0
        await ff.until(lambda: all(not ff.link(u).truth().armed for u in ff.mission.uav_ids))
        await ff.clock.sleep(300.0)
        for u in ff.mission.uav_ids:
            ff.link(u).battery_percent = 100.0

    ff = await run_fake(m, tmp_path, script)
    s = ff.summary
    assert s is not None and s.reason == "time_limit" and s.t_s >= 900, s
    waits = [r for r in ff.records("event") if r["kind"] == "no_uav_wait"]
    assert len(waits) == 1 and waits[0]["uav"] in m.uav_ids and waits[0]["ready_in_s"] > 0, waits
    summary = ff.records("summary")[0]
    assert summary["uav_waits"] == 1 and summary["empty_sky_s"] > NO_UAV_GIVE_UP_S
    assert summary["rejoins"] >= 3
    assert any("waiting for" in (line or "") for line in map(_line, ff.seen))


def _line(e):
    from swarmctl.cli.run import event_line

    return event_line(e)


async def test_the_rotation_rule_sends_some_home_early_from_telemetry_and_keeps_the_rest_up(tmp_path: Path) -> None:
    """fleet.rotation spread in flight: four batteries reading 60 % together are due home within
    the same round; spaced a quarter of a battery's flight apart, the two that would go first
    leave now (the controller's request, not the threshold's) and two stay on patrol."""
    m = make_mission(4, ports=[20331, 20332, 20333, 20334],
                     coverage={"beta": 1.0, "mode": "patrol", "duration_s": 200, "revisit_s": 60},
                     fleet={"endurance_s": 1200.0, "swap_s": 60.0, "rotation": "spread"})

    async def script(ff) -> None:
        await ff.rounds_done(2)
        for u in ff.mission.uav_ids:
            ff.link(u).battery_percent = 60.0

    ff = await run_fake(m, tmp_path, script)
    assert ff.summary is not None and ff.summary.reason == "time_limit"
    left = [r for r in ff.records("event") if r["kind"] == "uav_state" and r["new"] == "left"]
    assert len(left) == 2, left
    assert all(r["reason"] == "rotation spread: battery 60%" for r in left), left
    states = ff.swarm.planner.states
    assert sorted(u for u in m.uav_ids if states[u].value == "active") == \
        sorted(set(m.uav_ids) - {r["uav"] for r in left})
    assert ff.records("summary")[0]["uav_waits"] == 0  # never nobody up
