"""Run-log records as Foxglove topics: the one mapping `export-mcap` writes to a file and
`run --foxglove` streams live.

Topics (one per record type of the log, plus what Foxglove's Map panel draws):
  /header, /round, /sample, /event, /command, /summary   each line of the log as it is
  /uav/<id>/fix        foxglove.LocationFix: the UAV's position (flight: every 2 Hz sample;
                       simulator: its node at each round)
  /map                 foxglove.GeoJSON: the area and the obstacles, once at the start
  /chain               foxglove.GeoJSON: each round's chain as a line from the base
  /visited             foxglove.GeoJSON: the visited nodes with their counts, whenever that set grows

Times are the run's mission seconds (flight: `t_s`; the simulator has no clock, so round r is at
r seconds). WGS84 comes from the header's origin; a run without one gets only the record topics.
`TopicMapper` takes the records in log order (header first) and keeps what later ones need: the
map, the frame, the visit counts so far.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..runlog.reader import Run
from .geojson import chain_feature, feature_collection, map_features, node_features

__all__ = ["TopicMapper", "Message", "schema_for", "LOCATION_FIX_SCHEMA", "GEOJSON_SCHEMA", "RECORD_TYPES",
           "stamp_ns"]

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

Message = tuple[str, float, dict[str, Any]]  # (topic, t_s, message)


def stamp_ns(t_s: float) -> int:
    return max(0, round(t_s * 1e9))


def _stamp(t_s: float) -> dict[str, int]:
    ns = stamp_ns(t_s)
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _record_schema(kind: str) -> dict[str, Any]:
    return {"title": f"swarmctl.{kind}", "description": f"a `{kind}` line of the swarmctl run log "
            "(docs/run-log.md)", "type": "object", "properties": {"type": {"const": kind}}}


def schema_for(topic: str) -> tuple[str, dict[str, Any]]:
    """(schema name, JSON schema) of a topic this module writes."""
    kind = topic.strip("/")
    if kind in RECORD_TYPES:
        return f"swarmctl.{kind}", _record_schema(kind)
    if topic.endswith("/fix"):
        return "foxglove.LocationFix", LOCATION_FIX_SCHEMA
    return "foxglove.GeoJSON", GEOJSON_SCHEMA


class TopicMapper:
    """Feed it the run's records in log order; each `feed` returns that record's messages.

    `fixes_from_rounds`: place each UAV at its assigned node every round (the simulator's logs,
    which have no samples); a flight takes its fixes from the samples."""

    def __init__(self, *, fixes_from_rounds: bool = False) -> None:
        self.fixes_from_rounds = fixes_from_rounds
        self.run: Run | None = None
        self._counts: np.ndarray[Any, np.dtype[np.int64]] | None = None
        self._seen = 0
        self._rounds = 0
        self._end_s = 0.0
        self.last_map: Message | None = None

    def feed(self, rec: dict[str, Any]) -> list[Message]:
        kind = rec.get("type")
        if kind == "header":
            return self._header(rec)
        if self.run is None or kind not in RECORD_TYPES:
            return []  # nothing before the header; `resume` and other lines have no topic
        if kind == "round":
            return self._round(rec)
        if kind == "summary":
            return [("/summary", float(rec.get("t_s", self._end_s)), rec)]
        t = float(rec.get("t_s", 0.0))
        if kind != "command":
            self._end_s = max(self._end_s, t)
        out: list[Message] = [(f"/{kind}", t, rec)]
        if kind == "sample" and not self.fixes_from_rounds:
            out += self._fix(str(rec["uav"]), t, float(rec["x_m"]), float(rec["y_m"]), float(rec.get("alt_m") or 0.0))
        return out

    def _header(self, rec: dict[str, Any]) -> list[Message]:
        self.run = Run(Path(str(rec.get("mission", "run"))), rec)
        n = len(rec.get("nodes", []))
        self._counts = np.zeros(n, dtype=np.int64)
        for k, v in (rec.get("counts") or {}).items():  # a resumed flight's restored counts
            self._counts[int(k)] = int(v)
        out: list[Message] = [("/header", 0.0, rec)]
        frame = self.run.frame
        if frame is not None:
            self.last_map = ("/map", 0.0, {"geojson": json.dumps(feature_collection(map_features(self.run, frame)))})
            out.append(self.last_map)
        return out

    def _fix(self, uav: str, t: float, x_m: float, y_m: float, up_m: float) -> list[Message]:
        assert self.run is not None
        frame = self.run.frame
        if frame is None:
            return []
        lat, lon, alt = frame.to_global(x_m, y_m, up_m)
        return [(f"/uav/{uav}/fix", t, {"timestamp": _stamp(t), "frame_id": uav, "latitude": lat, "longitude": lon,
                                        "altitude": alt, "position_covariance": [0.0] * 9,
                                        "position_covariance_type": UNKNOWN_COVARIANCE})]

    def _round(self, rec: dict[str, Any]) -> list[Message]:
        run, counts = self.run, self._counts
        assert run is not None and counts is not None
        t = float(rec["t_s"]) if "t_s" in rec else float(rec.get("round", self._rounds))
        self._rounds += 1
        self._end_s = max(self._end_s, t)
        out: list[Message] = [("/round", t, rec)]
        for v in rec.get("visits", []):
            counts[int(v)] += 1
        frame = run.frame
        if frame is None:
            return out
        if self.fixes_from_rounds:
            xy, layers = run.xy_m, run.header.get("layers_m") or {}
            for uav, node in rec.get("assignment", {}).items():
                out += self._fix(uav, t, float(xy[node, 0]), float(xy[node, 1]), float(layers.get(uav, 0.0)))
        out.append(("/chain", t, {"geojson": json.dumps(feature_collection([chain_feature(run, frame, rec)]))}))
        visited = int((counts > 0).sum())
        if visited > self._seen:
            self._seen = visited
            feats = [f for f in node_features(run, frame, counts.tolist()) if f["properties"]["visits"] > 0]
            out.append(("/visited", t, {"geojson": json.dumps(feature_collection(feats))}))
        return out
