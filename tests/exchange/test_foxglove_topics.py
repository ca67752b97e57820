"""The record -> Foxglove topic mapping shared by `export-mcap` and `run --foxglove`."""

from __future__ import annotations

import json

import pytest

from swarmctl.core.geo import LocalFrame
from swarmctl.exchange.foxglove_topics import TopicMapper, schema_for
from swarmctl.exchange.mcap import run_messages
from swarmctl.runlog.reader import Run

ORIGIN = {"lat_deg": 44.4056, "lon_deg": 8.9463, "alt_amsl_m": 50.0}
HEADER = {"type": "header", "mission": "t", "mode": "flight", "uavs": ["a", "b"], "base": 0, "origin": ORIGIN,
          "nodes": [[0, 0.0, 0.0], [1, 10.0, 0.0], [2, 20.0, 0.0]], "edges": [[0, 1, 1.0], [1, 0, 1.0],
                                                                             [1, 2, 1.0], [2, 1, 1.0]],
          "obstacles": [[4.0, 4.0, 2.0, 3.0]], "area": [[0, 0], [20, 0], [20, 10], [0, 10]]}


def _round(i: int, visits: list[int], t_s: float) -> dict:
    return {"type": "round", "round": i, "t_s": t_s, "master": "a", "chain": [0, 1], "visits": visits,
            "assignment": {"a": 1, "b": 0}}


def _sample(uav: str, t_s: float, x_m: float, y_m: float) -> dict:
    return {"type": "sample", "t_s": t_s, "uav": uav, "x_m": x_m, "y_m": y_m, "alt_m": 6.0}


def test_each_record_maps_to_its_topics_with_foxglove_schemas():
    m = TopicMapper()
    assert m.feed(_sample("a", 0.0, 1.0, 1.0)) == []  # nothing before the header
    first = m.feed(HEADER)
    assert [t for t, _, _ in first] == ["/header", "/map"]
    features = json.loads(first[1][2]["geojson"])["features"]
    assert [f["properties"]["kind"] for f in features] == ["area", "obstacle"]
    frame = LocalFrame(ORIGIN["lat_deg"], ORIGIN["lon_deg"], ORIGIN["alt_amsl_m"])
    (_, _, rec), (topic, t, fix) = m.feed(_sample("b", 3.5, 12.0, -4.0))
    assert rec["uav"] == "b" and topic == "/uav/b/fix" and t == 3.5
    lat, lon, alt = frame.to_global(12.0, -4.0, 6.0)
    assert (fix["latitude"], fix["longitude"], fix["altitude"]) == pytest.approx((lat, lon, alt))
    assert fix["timestamp"] == {"sec": 3, "nsec": 500_000_000} and fix["frame_id"] == "b"
    grew = m.feed(_round(0, [1], 4.0))
    assert [t for t, _, _ in grew] == ["/round", "/chain", "/visited"]
    visited = json.loads(grew[2][2]["geojson"])["features"]
    assert [(f["properties"]["node"], f["properties"]["visits"]) for f in visited] == [(1, 1)]
    same = m.feed(_round(1, [1], 8.0))  # the visited set did not grow: no /visited
    assert [t for t, _, _ in same] == ["/round", "/chain"]
    assert [t for t, _, _ in m.feed(_round(2, [2], 9.0))] == ["/round", "/chain", "/visited"]
    assert m.feed({"type": "resume", "round": 3}) == []
    (summary,) = m.feed({"type": "summary", "reason": "covered"})  # no t_s: at the last time seen
    assert summary[:2] == ("/summary", 9.0)
    for topic, name in [("/round", "swarmctl.round"), ("/uav/x/fix", "foxglove.LocationFix"),
                        ("/visited", "foxglove.GeoJSON"), ("/map", "foxglove.GeoJSON")]:
        got_name, schema = schema_for(topic)
        assert got_name == name and schema["title"] == name


def test_a_run_without_an_origin_gets_only_the_record_topics():
    m = TopicMapper()
    header = {k: v for k, v in HEADER.items() if k != "origin"}
    topics = [t for rec in (header, _sample("a", 1.0, 2.0, 3.0), _round(0, [1], 2.0)) for t, _, _ in m.feed(rec)]
    assert topics == ["/header", "/sample", "/round"]


def test_simulator_logs_place_each_uav_at_its_node_every_round():
    m = TopicMapper(fixes_from_rounds=True)
    m.feed({**HEADER, "layers_m": {"a": 6.0, "b": 8.0}})
    out = m.feed({k: v for k, v in _round(0, [1], 0.0).items() if k != "t_s"} | {"round": 5})
    fixes = {t: msg for t, _, msg in out if t.endswith("/fix")}
    frame = LocalFrame(ORIGIN["lat_deg"], ORIGIN["lon_deg"], ORIGIN["alt_amsl_m"])
    assert fixes["/uav/a/fix"]["latitude"] == pytest.approx(frame.to_global(10.0, 0.0, 6.0)[0])
    assert fixes["/uav/b/fix"]["altitude"] == pytest.approx(frame.to_global(0.0, 0.0, 8.0)[2])
    assert all(t == 5.0 for _, t, _ in out)  # no clock: round r at r seconds


def test_the_file_export_is_the_live_mapping_of_the_same_records(tmp_path):
    recs = [HEADER, _sample("a", 0.5, 1.0, 0.0), _round(0, [1], 1.0), _sample("b", 1.5, 2.0, 0.0),
            {"type": "event", "t_s": 1.7, "kind": "x"}, _round(1, [2], 2.0), {"type": "summary", "t_s": 3.0}]
    run = Run(tmp_path / "r.jsonl", HEADER, rounds=[recs[2], recs[5]], samples=[recs[1], recs[3]],
              events=[recs[4]], summary=recs[6])
    live = TopicMapper()
    streamed = [m for rec in recs for m in live.feed(rec)]
    # the same messages; only their order differs (the file's is by time, the stream's the log's)
    key = lambda m: (m[1], m[0], json.dumps(m[2], sort_keys=True))  # noqa: E731
    assert sorted(run_messages(run), key=key) == sorted(streamed, key=key)
