"""A run as GeoJSON (RFC 7946) for GIS tools: the area, the obstacles, every grid node with its
visit count, the base, and each round's chain, in WGS84 through the run's origin.

Positions are [longitude, latitude] (RFC 7946's order), rounded to 1e-8 degrees (about a
millimetre); polygon rings are closed and wound counter-clockwise (the RFC's right-hand rule).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from ..core.geo import LocalFrame
from ..runlog.reader import Run

__all__ = ["run_geojson", "lonlat", "ring", "feature_collection"]


def lonlat(frame: LocalFrame, x_m: float, y_m: float) -> list[float]:
    lat, lon, _ = frame.to_global(float(x_m), float(y_m), 0.0)
    return [round(lon, 8), round(lat, 8)]


def ring(frame: LocalFrame, pts: Sequence[Sequence[float]]) -> list[list[float]]:
    """A closed counter-clockwise ring."""
    pts = [(float(p[0]), float(p[1])) for p in pts]
    area2 = sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(pts, [*pts[1:], pts[0]], strict=True))
    if area2 < 0:
        pts = pts[::-1]
    out = [lonlat(frame, x, y) for x, y in pts]
    return [*out, out[0]]


def _feature(geometry: dict[str, Any], **props: Any) -> dict[str, Any]:
    return {"type": "Feature", "geometry": geometry, "properties": props}


def feature_collection(features: list[dict[str, Any]]) -> dict[str, Any]:
    return {"type": "FeatureCollection", "features": features}


def map_features(run: Run, frame: LocalFrame) -> list[dict[str, Any]]:
    """The area and the obstacles (boxes and polygons)."""
    feats = [_feature({"type": "Polygon", "coordinates": [ring(frame, run.area)]}, kind="area", mission=run.name)]
    for i, (x, y, w, h) in enumerate(run.boxes):
        feats.append(_feature({"type": "Polygon", "coordinates": [ring(frame, [(x, y), (x + w, y), (x + w, y + h),
                                                                                 (x, y + h)])]},
                              kind="obstacle", shape="box", index=i))
    for i, verts in enumerate(run.polygons):
        feats.append(_feature({"type": "Polygon", "coordinates": [ring(frame, verts)]},
                              kind="obstacle", shape="polygon", index=i))
    return feats


def node_features(run: Run, frame: LocalFrame, counts: Sequence[int]) -> list[dict[str, Any]]:
    hops, targets, base = run.hops, set(run.targets), run.base
    return [_feature({"type": "Point", "coordinates": lonlat(frame, x, y)}, kind="node", node=i,
                     visits=int(counts[i]), hop=int(hops[i]), base=i == base, target=i in targets)
            for i, (x, y) in enumerate(run.xy_m.tolist())]


def chain_feature(run: Run, frame: LocalFrame, rec: dict[str, Any]) -> dict[str, Any]:
    xy = run.xy_m
    coords = [lonlat(frame, *xy[int(n)]) for n in rec.get("chain", [])]
    geometry = {"type": "LineString", "coordinates": coords} if len(coords) >= 2 else \
        {"type": "Point", "coordinates": lonlat(frame, *xy[run.base])}
    return _feature(geometry, kind="chain", round=rec.get("round"), master=rec.get("master"),
                    comm_cost=rec.get("comm_cost"), bottleneck_cost=rec.get("bottleneck_cost"), t_s=rec.get("t_s"))


def run_geojson(run: Run) -> dict[str, Any]:
    """The whole run as one FeatureCollection (the run must have an origin)."""
    frame = run.frame
    if frame is None:
        raise ValueError("the run log has no origin")
    base_xy = run.xy_m[run.base]
    feats = map_features(run, frame) + node_features(run, frame, run.final_counts().tolist())
    feats.append(_feature({"type": "Point", "coordinates": lonlat(frame, *base_xy)}, kind="base", node=run.base))
    feats += [chain_feature(run, frame, r) for r in run.rounds]
    return feature_collection(feats)
