"""A run log as an MCAP file with JSON messages, so Foxglove replays it on its Map panel.

Topics (one per record type of the log, plus what the Map panel draws):
  /header, /round, /sample, /event, /command, /summary   each line of the log as it is
  /uav/<id>/fix        foxglove.LocationFix: the UAV's position (flight: every 2 Hz sample;
                       simulator: its node at each round)
  /map                 foxglove.GeoJSON: the area and the obstacles, once at the start
  /chain               foxglove.GeoJSON: each round's chain as a line from the base
  /visited             foxglove.GeoJSON: the visited nodes with their counts, whenever that set grows

Times are the run's mission seconds (flight: `t_s`; the simulator has no clock, so round r is at
r seconds). WGS84 comes from the log's origin; a log without one gets only the record topics.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from mcap.writer import CompressionType, Writer

from .geojson import chain_feature, feature_collection, map_features, node_features
from .report.runfile import Run

__all__ = ["write_mcap", "LOCATION_FIX_SCHEMA", "GEOJSON_SCHEMA"]

# The parts of Foxglove's message schemas (foxglove.LocationFix, foxglove.GeoJSON) we fill in.
_TIME = {"type": "object", "title": "time",
         "properties": {"sec": {"type": "integer", "minimum": 0},
                        "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}}}
LOCATION_FIX_SCHEMA = {
    "title": "foxglove.LocationFix", "description": "A navigation satellite fix", "type": "object",
    "properties": {
        "timestamp": _TIME, "frame_id": {"type": "string"},
        "latitude": {"type": "number"}, "longitude": {"type": "number"}, "altitude": {"type": "number"},
        "position_covariance": {"type": "array", "items": {"type": "number"}, "minItems": 9, "maxItems": 9},
        "position_covariance_type": {"type": "integer", "minimum": 0, "maximum": 3},
    },
}
GEOJSON_SCHEMA = {"title": "foxglove.GeoJSON", "description": "GeoJSON data for annotating maps",
                  "type": "object", "properties": {"geojson": {"type": "string"}}}
RECORD_TYPES = ("header", "round", "sample", "event", "command", "summary")
UNKNOWN_COVARIANCE = 0


def _stamp(t_s: float) -> dict[str, int]:
    ns = max(0, round(t_s * 1e9))
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _record_schema(kind: str) -> dict[str, Any]:
    return {"title": f"swarmctl.{kind}", "description": f"a `{kind}` line of the swarmctl run log "
            "(the README's run log format)", "type": "object", "properties": {"type": {"const": kind}}}


def _messages(run: Run) -> list[tuple[str, float, dict[str, Any]]]:
    """(topic, t_s, message) for the whole run, not yet in time order."""
    times = run.round_times_s() or [float(r.get("round", i)) for i, r in enumerate(run.rounds)]
    end = max([*times, *(float(s["t_s"]) for s in run.samples), *(float(e["t_s"]) for e in run.events)], default=0.0)
    out: list[tuple[str, float, dict[str, Any]]] = [("/header", 0.0, run.header)]
    out += [("/round", t, r) for t, r in zip(times, run.rounds, strict=True)]
    out += [("/sample", float(s["t_s"]), s) for s in run.samples]
    out += [("/event", float(e["t_s"]), e) for e in run.events]
    out += [("/command", float(c.get("t_s", 0.0)), c) for c in run.commands]
    if run.summary is not None:
        out.append(("/summary", float(run.summary.get("t_s", end)), run.summary))
    frame = run.frame
    if frame is None:
        return out

    def fix(uav: str, t: float, x_m: float, y_m: float, up_m: float) -> tuple[str, float, dict[str, Any]]:
        lat, lon, alt = frame.to_global(x_m, y_m, up_m)
        return (f"/uav/{uav}/fix", t, {"timestamp": _stamp(t), "frame_id": uav, "latitude": lat, "longitude": lon,
                                       "altitude": alt, "position_covariance": [0.0] * 9,
                                       "position_covariance_type": UNKNOWN_COVARIANCE})

    def geo(topic: str, t: float, features: list[dict[str, Any]]) -> tuple[str, float, dict[str, Any]]:
        return (topic, t, {"geojson": json.dumps(feature_collection(features))})

    out.append(geo("/map", 0.0, map_features(run, frame)))
    xy = run.xy_m
    if run.samples:
        out += [fix(str(s["uav"]), float(s["t_s"]), float(s["x_m"]), float(s["y_m"]), float(s.get("alt_m") or 0.0))
                for s in run.samples]
    else:
        layers = run.header.get("layers_m") or {}
        for t, r in zip(times, run.rounds, strict=True):
            for uav, node in r.get("assignment", {}).items():
                out.append(fix(uav, t, float(xy[node, 0]), float(xy[node, 1]), float(layers.get(uav, 0.0))))
    counts_after = run.counts_after()
    seen = 0
    for i, (t, r) in enumerate(zip(times, run.rounds, strict=True)):
        out.append(geo("/chain", t, [chain_feature(run, frame, r)]))
        counts = counts_after[i]
        if int((counts > 0).sum()) > seen:
            seen = int((counts > 0).sum())
            out.append(geo("/visited", t, [f for f in node_features(run, frame, counts.tolist())
                                           if f["properties"]["visits"] > 0]))
    return out


def write_mcap(run: Run, path: str | Path) -> dict[str, int]:
    """Write the run to `path`; returns how many messages went to each topic."""
    messages = sorted(_messages(run), key=lambda m: m[1])  # stable: the log's order within a time
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    counts: dict[str, int] = {}
    with p.open("wb") as f:
        writer = Writer(f, compression=CompressionType.ZSTD)
        writer.start(profile="", library="swarmctl")
        schemas = {kind: writer.register_schema(f"swarmctl.{kind}", "jsonschema",
                                                json.dumps(_record_schema(kind)).encode()) for kind in RECORD_TYPES}
        fix_id = writer.register_schema("foxglove.LocationFix", "jsonschema", json.dumps(LOCATION_FIX_SCHEMA).encode())
        geo_id = writer.register_schema("foxglove.GeoJSON", "jsonschema", json.dumps(GEOJSON_SCHEMA).encode())
        channels: dict[str, int] = {}
        for topic, t_s, msg in messages:
            if topic not in channels:
                kind = topic.strip("/")
                schema = schemas[kind] if kind in schemas else fix_id if topic.endswith("/fix") else geo_id
                channels[topic] = writer.register_channel(topic, "json", schema)
            ns = max(0, round(t_s * 1e9))
            writer.add_message(channels[topic], log_time=ns, data=json.dumps(msg).encode(), publish_time=ns,
                               sequence=counts.get(topic, 0))
            counts[topic] = counts.get(topic, 0) + 1
        writer.finish()  # type: ignore[no-untyped-call]
    return counts
