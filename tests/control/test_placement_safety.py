"""Placement (homes near the base, origin: auto, home altitudes) and vehicle-side safety
(fence and link-loss failsafe), as rules and through the shell with fake vehicles."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest

from swarmctl.control.clock import ManualClock
from swarmctl.control.decide.placement import Home, check_placement, frame_for_homes
from swarmctl.control.decide.safety import GF_ACTION, NAV_DLL_ACT, readback_problems, safety_plan
from swarmctl.control.fake import FakeHub
from swarmctl.control.link import SetupError
from swarmctl.control.swarm import Swarm
from swarmctl.core.geo import LocalFrame
from swarmctl.mission import PX4_SITL_HOME, Mission

from .fakeflight import run_fake
from .harness import make_mission

GENOA = LocalFrame(44.4056, 8.9463, 50.0)


def mission(n: int = 3, **sections: Any) -> Mission:
    return make_mission(n, ports=[23001 + i for i in range(n)], **sections)


def test_a_home_far_from_the_base_is_refused_with_distance_and_bearing() -> None:
    zurich = Home("uav2", PX4_SITL_HOME.lat_deg, PX4_SITL_HOME.lon_deg, 488.0)
    lat, lon, _ = GENOA.to_global(3.0, 2.0, 0.0)
    near = Home("uav1", lat, lon, 50.0)
    r = check_placement([near, zurich], GENOA, (2.5, 2.5), launch_radius_m=30.0, home_spread_m=5.0)
    (line,) = r.refused
    assert line.startswith("uav2:") and " km from the base station" in line
    km = float(line.split(" is ")[1].split(" km")[0])
    assert 300 < km < 360  # Genoa to Zurich
    bearing = float(line.split("bearing ")[1].split(" deg")[0])
    assert 340 < bearing < 360  # Zurich lies north, a little west, of Genoa
    assert r.spread_problem is not None and "438.0 m" in r.spread_problem


def test_origin_auto_puts_the_base_at_the_centroid_of_the_homes() -> None:
    spots = [PX4_SITL_HOME.lat_deg + d for d in (0.0, 0.00001, 0.00002)]
    homes = [Home(f"u{i}", lat, PX4_SITL_HOME.lon_deg, 488.0 + i) for i, lat in enumerate(spots)]
    frame = frame_for_homes(homes, (35.0, 35.0))
    xs = [frame.to_local(h.lat_deg, h.lon_deg, 488.0)[:2] for h in homes]
    cx, cy = sum(x for x, _ in xs) / 3, sum(y for _, y in xs) / 3
    assert math.hypot(cx - 35.0, cy - 35.0) < 0.01 and frame.alt_amsl_m == pytest.approx(489.0)
    assert check_placement(homes, frame, (35.0, 35.0), launch_radius_m=5.0, home_spread_m=5.0).refused == ()


def test_the_safety_plan_maps_mission_words_to_px4_parameters_and_checks_the_read_back() -> None:
    plan = safety_plan(GENOA, bounds_m=(0, 0, 20, 20), base_xy_m=(2.5, 2.5), margin_m=10.0, max_altitude_m=120.0,
                       fence=True, fence_action="rtl", link_loss_action="land", link_loss_timeout_s=7.5)
    params = dict(plan.params)
    assert params["NAV_DLL_ACT"] == NAV_DLL_ACT["land"] == 3 and params["COM_DL_LOSS_T"] == 8
    assert params["GF_ACTION"] == GF_ACTION["rtl"] == 3 and params["GF_MAX_VER_DIST"] == 120.0
    assert params["GF_MAX_HOR_DIST"] == pytest.approx(math.hypot(27.5, 27.5) + 10.0, abs=0.1)
    corners = [GENOA.to_local(lat, lon, 50.0)[:2] for lat, lon in plan.fence]
    assert [(round(x, 3), round(y, 3)) for x, y in corners] == [(-10, -10), (30, -10), (30, 30), (-10, 30)]
    assert readback_problems(plan, {k: float(v) for k, v in plan.params}, [list(plan.fence)]) == []
    bad = {**{k: float(v) for k, v in plan.params}, "NAV_DLL_ACT": 0.0}
    assert readback_problems(plan, bad, []) == ["NAV_DLL_ACT reads 0.0, not 3",
                                                "the fence reads 0 polygon(s), not the one uploaded"]
    off = safety_plan(GENOA, bounds_m=(0, 0, 20, 20), base_xy_m=(2.5, 2.5), margin_m=10.0, max_altitude_m=120.0,
                      fence=False, fence_action="rtl", link_loss_action="rtl", link_loss_timeout_s=10.0)
    assert off.fence == () and {k for k, _ in off.params} == {"NAV_DLL_ACT", "COM_DL_LOSS_T"}


async def test_every_vehicle_holds_its_safety_settings_before_it_takes_off(tmp_path: Path) -> None:
    ff = await run_fake(mission(3, safety={"fence": True, "fence_action": "land", "link_loss_action": "rtl",
                                            "link_loss_timeout_s": 5.0}), tmp_path)
    assert ff.summary is not None and ff.summary.covered
    for u in ff.mission.uav_ids:
        link = ff.link(u)
        assert link.params["NAV_DLL_ACT"] == 2 and link.params["COM_DL_LOSS_T"] == 5 and link.params["GF_ACTION"] == 5
        assert len(link.fences) == 1 and len(link.fences[0]) == 4
        names = [c for _, c in link.commands]
        assert names.index("download_fence") < names.index("arm")  # read back before arming
    assert len([r for r in ff.records("event") if r["kind"] == "vehicle_safety"]) == 3


async def test_a_vehicle_that_ignores_its_safety_settings_does_not_fly(tmp_path: Path) -> None:
    clock = ManualClock(10.0)
    m = mission(3)
    hub = FakeHub(m, clock)
    real = hub.links["uav2"].set_param

    async def deaf(name: str, value: int | float) -> None:
        await real(name, 0 if name == "NAV_DLL_ACT" else value)  # acknowledged, not applied

    hub.links["uav2"].set_param = deaf  # type: ignore[method-assign]
    ff = await run_fake(m, tmp_path, hub=hub)
    assert ff.reasons("uav2")[0] == "vehicle safety: NAV_DLL_ACT reads 0.0, not 2"
    assert "arm" not in [c for _, c in hub.links["uav2"].commands]
    assert ff.summary is not None and ff.summary.covered  # the others flew


async def test_vehicles_away_from_the_base_are_refused_before_anything_flies(tmp_path: Path) -> None:
    clock = ManualClock(10.0)
    m = mission(3)
    hub = FakeHub(m, clock)
    hub.links["uav3"].home_xy_m = (900.0, 0.0)
    hub.links["uav3"].__post_init__()
    with pytest.raises(SetupError, match=r"uav3: its home .* is 898 m from the base station, bearing 90 deg"):
        async with clock.running(), Swarm(m, clock=clock, hub_factory=hub):
            pass
    assert not any(c == "arm" for link in hub.links.values() for _, c in link.commands)


async def test_home_altitudes_that_differ_are_reported_or_refused(tmp_path: Path) -> None:
    for mode in ("warn", "refuse"):
        clock = ManualClock(10.0)
        m = mission(3, flight={**mission(3).flight.model_dump(), "on_home_spread": mode, "home_spread_m": 3.0})
        hub = FakeHub(m, clock)
        hub.links["uav2"].home_alt_amsl_m = 60.0  # 10 m above the others
        if mode == "refuse":
            with pytest.raises(SetupError, match="home altitudes differ by 10.0 m"):
                async with clock.running(), Swarm(m, clock=clock, hub_factory=hub):
                    pass
            continue
        ff = await run_fake(m, tmp_path, hub=hub)
        (homes,) = [r for r in ff.records("event") if r["kind"] == "homes"]
        assert "differ by 10.0 m" in homes["spread_problem"] and ff.summary is not None and ff.summary.covered


async def test_origin_auto_flies_around_the_homes(tmp_path: Path) -> None:
    m = mission(3)
    m = m.model_copy(update={"origin": PX4_SITL_HOME.model_copy(update={"auto": True})})
    ff = await run_fake(m, tmp_path)
    header = ff.records()[0]
    assert ff.summary is not None and ff.summary.covered
    assert abs(header["origin"]["lat_deg"] - PX4_SITL_HOME.lat_deg) < 0.001


async def test_a_late_uav_standing_elsewhere_is_not_brought_in(tmp_path: Path) -> None:
    clock = ManualClock(10.0)
    m = mission(3, flight={**mission(3).flight.model_dump(), "quorum": 2}, coverage={"beta": 1.0, "min_visits": 3})
    hub = FakeHub(m, clock, late={"uav3": 10.0})
    hub.links["uav3"].home_xy_m = (500.0, 500.0)
    hub.links["uav3"].__post_init__()
    ff = await run_fake(m, tmp_path, hub=hub)
    assert any(r["kind"] == "placement_refused" and r["uav"] == "uav3" for r in ff.records("event"))
    assert "active" not in ff.states("uav3") and not [c for _, c in hub.links["uav3"].commands if c == "arm"]
