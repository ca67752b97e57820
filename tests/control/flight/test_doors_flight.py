"""A real flight's log (controller + mavsdk + sitl_stub over UDP loopback) through the doors:
the report (battery curves, flight events, mission time), MCAP read back with the `mcap`
reader (a topic per record type, LocationFix per UAV, GeoJSON map, chain and visits), and
the report page in headless Chromium."""

from __future__ import annotations

import asyncio
import json
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from swarmctl.cli import main
from swarmctl.core.geo import LocalFrame
from tests.report_tools import assert_not_blank, chromium, console_lines, needs_chromium

from ..harness import check_log, flight, make_mission

pytestmark = [pytest.mark.slow, pytest.mark.timeout(300)]


@pytest.fixture(scope="module")
def flight_log(tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp("flight")
    mission = make_mission(3)

    async def fly() -> None:
        async with flight(mission, tmp) as (_fleet, swarm):
            summary = await asyncio.wait_for(swarm.run(), 200)
            assert summary.covered

    asyncio.run(fly())
    check_log(tmp / "run.jsonl", mission)
    return tmp / "run.jsonl"


def _records(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def test_the_flight_report_has_battery_curves_events_and_mission_time(flight_log, tmp_path):
    out = tmp_path / "report"
    assert main(["report", str(flight_log), "--out", str(out)]) == 0
    assert_not_blank(out / "battery.png")
    page = (out / "index.html").read_text()
    assert "<h2>Battery</h2>" in page and "<h2>Flight events</h2>" in page and "preflight_done" in page
    recs = _records(flight_log)
    samples = [r for r in recs if r["type"] == "sample"]
    assert any(s["battery_percent"] is not None for s in samples)  # the samples now carry the battery
    assert all(s["battery_percent"] is None or 0 <= s["battery_percent"] <= 100 for s in samples)
    assert f"<td>t_s</td><td>{recs[-1]['t_s']:.4g}</td>" in page
    # idleness from a flight log: the summary's steady-state figure and the stalest target on the map
    idle = page[page.index("<h2>Idleness</h2>"):]
    assert f"<td>worst idleness, steady state (s)</td><td>{recs[-1]['idleness_max_s']:.4g}</td>" in idle
    assert_not_blank(out / "idleness-map.png")


@needs_chromium
def test_the_flight_report_in_a_real_browser(flight_log, tmp_path):
    out = tmp_path / "report"
    assert main(["report", str(flight_log), "--out", str(out)]) == 0
    dom = chromium(out / "index.html", "--dump-dom")
    assert dom.returncode == 0 and console_lines(dom.stderr) == []
    assert "<b>mission time: </b>" in dom.stdout
    shot = tmp_path / "shot.png"
    assert chromium(out / "index.html", f"--screenshot={shot}", "--window-size=1200,1400").returncode == 0
    assert_not_blank(shot, min_inked=0.1)


def test_mcap_reads_back_with_a_topic_per_record_type_and_foxglove_schemas(flight_log, tmp_path):
    out = tmp_path / "run.mcap"
    assert main(["export-mcap", str(flight_log), "--out", str(out)]) == 0
    recs = _records(flight_log)
    header = recs[0]
    with out.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        schemas = {s.id: s for s in summary.schemas.values()}
        channels = {c.topic: c for c in summary.channels.values()}
        # in the file's own order: the export writes them in time order
        messages = [(ch.topic, msg, json.loads(msg.data)) for _s, ch, msg in reader.iter_messages(log_time_order=False)]
    uavs = header["uavs"]
    want = {"/header", "/round", "/sample", "/event", "/command", "/summary", "/map", "/chain", "/visited"}
    want |= {f"/uav/{u}/fix" for u in uavs}
    assert set(channels) == want
    assert all(c.message_encoding == "json" for c in channels.values())
    for topic, name in [("/map", "foxglove.GeoJSON"), ("/chain", "foxglove.GeoJSON"), ("/visited", "foxglove.GeoJSON"),
                        *((f"/uav/{u}/fix", "foxglove.LocationFix") for u in uavs), ("/round", "swarmctl.round")]:
        schema = schemas[channels[topic].schema_id]
        assert schema.name == name and schema.encoding == "jsonschema"
        assert json.loads(schema.data)["title"] == name
    by_topic: dict[str, list] = {}
    for topic, msg, data in messages:
        by_topic.setdefault(topic, []).append((msg, data))
    for kind in ("round", "sample", "event", "command"):
        assert [d for _m, d in by_topic[f"/{kind}"]] == [r for r in recs if r["type"] == kind]
    assert by_topic["/summary"][0][1] == recs[-1] and by_topic["/header"][0][1] == header
    times = [m.log_time for _t, m, _d in messages]
    assert times == sorted(times)
    # every LocationFix is its sample's position, in WGS84 through the log's origin
    o = header["origin"]
    frame = LocalFrame(o["lat_deg"], o["lon_deg"], o["alt_amsl_m"])
    samples = {(r["uav"], r["t_s"]): r for r in recs if r["type"] == "sample"}
    for u in uavs:
        fixes = by_topic[f"/uav/{u}/fix"]
        assert len(fixes) == sum(1 for k in samples if k[0] == u)
        for msg, fix in fixes:
            t_s = fix["timestamp"]["sec"] + fix["timestamp"]["nsec"] / 1e9
            s = samples[(u, round(t_s, 3))]
            assert msg.log_time == round(s["t_s"] * 1e9)
            x, y, up = frame.to_local(fix["latitude"], fix["longitude"], fix["altitude"])
            assert abs(x - s["x_m"]) < 1e-6 and abs(y - s["y_m"]) < 1e-6 and abs(up - s["alt_m"]) < 1e-6
            assert fix["frame_id"] == u and len(fix["position_covariance"]) == 9
    # the map, each round's chain and the growing set of visited nodes, as GeoJSON strings
    (map_msg,) = by_topic["/map"]
    kinds = [f["properties"]["kind"] for f in json.loads(map_msg[1]["geojson"])["features"]]
    assert kinds[0] == "area" and kinds.count("obstacle") == len(header["obstacles"])
    rounds = [r for r in recs if r["type"] == "round"]
    assert len(by_topic["/chain"]) == len(rounds)
    for (_m, chain), r in zip(by_topic["/chain"], rounds, strict=True):
        (feat,) = json.loads(chain["geojson"])["features"]
        assert feat["properties"]["round"] == r["round"]
    visited = [json.loads(d["geojson"])["features"] for _m, d in by_topic["/visited"]]
    sizes = [len(v) for v in visited]
    assert sizes == sorted(sizes) and len(set(sizes)) == len(sizes)  # sent only when the set grows
    final = {f["properties"]["node"]: f["properties"]["visits"] for f in visited[-1]}
    assert final == {int(k): v for k, v in recs[-1]["counts"].items() if v > 0}


async def test_a_flight_round_a_polygon_obstacle_never_enters_it(tmp_path):
    from swarmctl.core.polygons import PolygonObstacle, segments_cross_polygons, strictly_inside_polygons

    tri = [[7.0, 6.0], [14.0, 8.0], [9.0, 14.0]]  # taller than every layer: every move goes round it
    mission = make_mission(3, obstacles={"polygons": [{"vertices": tri}]})
    async with flight(mission, tmp_path) as (_fleet, swarm):
        summary = await asyncio.wait_for(swarm.run(), 200)
    assert summary.covered and set(summary.landed) == set(mission.uav_ids)
    recs = check_log(tmp_path / "run.jsonl", mission)
    poly = PolygonObstacle(tuple(map(tuple, tri)))
    assert recs[0]["obstacle_polygons"] == [{"vertices": tri, "top_m": None}]
    routes = [r for r in recs if r["type"] == "event" and r["kind"] == "route"]
    assert routes  # some moves had to go round it
    gotos: dict[str, list[tuple[float, float]]] = {}
    for r in recs:
        if r["type"] == "command":
            gotos.setdefault(r["uav"], []).append((r["x_m"], r["y_m"]))
    for legs in gotos.values():  # every commanded leg between consecutive gotos stays out of it
        a = np.array(legs[:-1])
        b = np.array(legs[1:])
        assert not segments_cross_polygons(a, b, [poly]).any()
    xy = np.array([[s["x_m"], s["y_m"]] for s in recs if s["type"] == "sample" and s["alt_m"] > 1.0])
    # flown positions: never deeper inside than the arrival tolerance a waypoint on a vertex allows
    inside = strictly_inside_polygons(xy, [poly], tol_m=mission.flight.arrive_tolerance_m)
    assert not inside.any(), xy[inside]
