"""Vehicle-side no-fly zones: preflight uploads the obstacles no layer may fly over as exclusion
polygons in the same fence mission as the inclusion fence, reads them back, and a normal flight
round the obstacles never breaches them (controller + mavsdk + sitl_stub over UDP loopback);
the rule that picks and shrinks them, as plain functions."""

from __future__ import annotations

import asyncio
from pathlib import Path

import pytest
import shapely

from swarmctl.control.decide.safety import (
    FENCE_ITEMS_MAX,
    homes_in_no_fly,
    no_fly_polygons,
    readback_problems,
    safety_plan,
)
from swarmctl.core.geo import LocalFrame
from swarmctl.core.geometry import Box
from swarmctl.core.polygons import PolygonObstacle

from ..harness import check_log, flight, make_mission, read

DEMO = (Path(__file__).resolve().parents[3] / "missions" / "demo.yaml").read_text()
TRIANGLE = [[21.0, 4.0], [27.0, 4.0], [24.0, 9.0]]
# the demo's tall box (no height: every layer goes round it), a triangle as tall, and a low box
# every layer flies over (its top 3 m, the lowest layer 10 m): only the first two are no-fly
OBSTACLES = {"boxes": [{"x_m": 14, "y_m": 14, "width_m": 4, "height_m": 4},
                       {"x_m": 4, "y_m": 20, "width_m": 4, "height_m": 4, "top_m": 3.0}],
             "polygons": [{"vertices": TRIANGLE}]}
FENCE_EXCLUSION = 5002


def test_only_obstacles_no_layer_may_fly_over_are_no_fly_each_shrunk_by_the_inset() -> None:
    tall, low, thin = Box(14, 14, 4, 4), Box(0, 0, 4, 4, top_m=3.0), Box(30, 30, 1.5, 10)
    near_top = Box(40, 40, 4, 4, top_m=13.5)  # within the 2 m clearance of the 15 m top layer
    tri = PolygonObstacle(((21.0, 4.0), (27.0, 4.0), (24.0, 9.0)))
    got = no_fly_polygons([tall, low, thin, near_top], [tri, PolygonObstacle(tri.vertices, top_m=5.0)],
                          top_layer_alt_m=15.0, clearance_m=2.0, inset_m=1.0)
    assert len(got) == 3  # tall, near_top, the tall triangle; the low ones fly over, the thin one keeps nothing
    assert sorted(got[0]) == [(15.0, 15.0), (15.0, 17.0), (17.0, 15.0), (17.0, 17.0)]
    assert sorted(got[1]) == [(41.0, 41.0), (41.0, 43.0), (43.0, 41.0), (43.0, 43.0)]
    shrunk = shapely.Polygon(got[2])
    assert shapely.Polygon(tri.vertices).contains(shrunk)
    # every point of the shrunk triangle lies at least the inset inside the obstacle
    assert shapely.Polygon(tri.vertices).exterior.distance(shrunk) == pytest.approx(1.0, abs=1e-3)
    (as_is,) = no_fly_polygons([tall], [], top_layer_alt_m=15.0, clearance_m=2.0, inset_m=0.0)
    assert sorted(as_is) == [(14.0, 14.0), (14.0, 18.0), (18.0, 14.0), (18.0, 18.0)]


def test_the_plan_fits_the_fence_storage_and_the_read_back_checks_the_exclusions() -> None:
    frame = LocalFrame(44.4056, 8.9463, 50.0)
    squares = [((x, 0.0), (x + 1.0, 0.0), (x + 1.0, 1.0), (x, 1.0)) for x in range(0, 40, 2)]
    plan = safety_plan(frame, bounds_m=(0, 0, 40, 40), base_xy_m=(1, 1), margin_m=5.0, max_altitude_m=60.0,
                       fence=True, fence_action="hold", link_loss_action="rtl", link_loss_timeout_s=10.0,
                       no_fly_m=squares)
    assert len(plan.exclusions) == (FENCE_ITEMS_MAX - 4) // 4 and plan.left_out == 20 - len(plan.exclusions)
    params = {k: float(v) for k, v in plan.params}
    exclusions = [list(e) for e in plan.exclusions]
    assert readback_problems(plan, params, [list(plan.fence)], exclusions) == []
    assert readback_problems(plan, params, [list(plan.fence)], exclusions[1:]) == [
        f"the fence reads {len(exclusions) - 1} exclusion polygon(s), not the {len(exclusions)} uploaded"]
    moved = [[(lat + 1e-5, lon) for lat, lon in exclusions[0]], *exclusions[1:]]
    assert readback_problems(plan, params, [list(plan.fence)], moved) != []
    inside, outside = frame.to_global(0.5, 0.5, 0.0), frame.to_global(1.5, 0.5, 0.0)
    (line,) = homes_in_no_fly(plan, [("u1", inside[0], inside[1]), ("u2", outside[0], outside[1])])
    assert line.startswith("u1: its home lies in no-fly obstacle 1")
    off = safety_plan(frame, bounds_m=(0, 0, 40, 40), base_xy_m=(1, 1), margin_m=5.0, max_altitude_m=60.0,
                      fence=False, fence_action="hold", link_loss_action="rtl", link_loss_timeout_s=10.0,
                      no_fly_m=squares)
    assert off.exclusions == () and off.left_out == 0


@pytest.mark.slow
@pytest.mark.timeout(300)
async def test_preflight_uploads_the_no_fly_polygons_reads_them_back_and_the_flight_never_breaches(tmp_path) -> None:
    mission = make_mission(3, DEMO, obstacles=OBSTACLES, targets=[])
    tol = mission.flight.arrive_tolerance_m
    frame = LocalFrame(mission.origin.lat_deg, mission.origin.lon_deg, mission.origin.alt_amsl_m)
    want = [shapely.box(14 + tol, 14 + tol, 18 - tol, 18 - tol),
            shapely.Polygon(TRIANGLE).buffer(-tol, join_style="mitre")]
    async with flight(mission, tmp_path) as (fleet, swarm):
        summary = await asyncio.wait_for(swarm.run(), 240)
        for sysid in (1, 2, 3):
            nav = fleet.vehicle(sysid).commander.nav
            fence = nav.store.lists[1]  # the fence mission each vehicle holds, as uploaded
            polygons: list[list[tuple[float, float]]] = []
            i = 0
            while i < len(fence):
                n = int(fence[i].p1)
                if fence[i].command == FENCE_EXCLUSION:
                    polygons.append([frame.to_local(v.x * 1e-7, v.y * 1e-7, 0.0)[:2] for v in fence[i:i + n]])
                i += n
            assert len(polygons) == 2, polygons
            for got, shape in zip(polygons, want, strict=True):
                assert shapely.Polygon(got).symmetric_difference(shape).area < 0.05  # the same, to the cm
            assert [a.inclusion for a in nav.geofence.areas] == [True, False, False]  # none discarded
            assert nav.geofence.breaches == 0, f"vehicle {sysid} breached its fence in a normal flight"
    assert summary.covered
    recs = check_log(tmp_path / "run.jsonl", mission)
    safety = [r for r in recs if r["type"] == "event" and r["kind"] == "vehicle_safety"]
    assert len(safety) == 3 and all(r["no_fly_polygons"] == 2 and r["no_fly_left_out"] == 0 for r in safety)
    routes = [r for r in read(tmp_path / "run.jsonl") if r["type"] == "event" and r["kind"] == "route"]
    assert routes, "no move went round an obstacle: the flight did not test the fence"
