"""Mission models for polygon obstacles and rally points (the `.plan` file's shapes).

Kept apart from mission.py so that module stays one screenful per idea; mission.py places
these in `obstacles.polygons` and `rally_points`. Coordinates are the mission frame's metres.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, model_validator

from ..core.polygons import polygon_problem

__all__ = ["PolygonSpec", "RallyPoint", "check_polygon", "MAX_POLYGONS"]

MAP_M = 100_000.0  # as mission.MAP_M: coordinates within 100 km
# Checking that a polygon is simple compares every pair of its edges: 100 polygons of 200
# vertices are 2 million pairs (a fraction of a second); a building or a QGC zone has far fewer.
MAX_POLYGONS = 100
MAX_VERTICES = 200

_Coord = Annotated[float, Field(strict=True, ge=-MAP_M, le=MAP_M, allow_inf_nan=False)]
_Top = Annotated[float, Field(strict=True, gt=0, le=10_000.0, allow_inf_nan=False)]


def check_polygon(vertices: tuple[tuple[float, float], ...] | None) -> None:
    """ValueError naming what makes `vertices` no simple polygon (pydantic turns it into the
    file:line problem of the field)."""
    if vertices is not None:
        why = polygon_problem(vertices)
        if why is not None:
            raise ValueError(why)


class PolygonSpec(BaseModel):
    """A polygon obstacle: a simple polygon's vertices in either winding order, and its top."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    vertices: Annotated[tuple[tuple[_Coord, _Coord], ...], Field(min_length=3, max_length=MAX_VERTICES)]
    top_m: _Top | None = None  # its top above the launch ground; absent: taller than every layer

    @model_validator(mode="after")
    def _simple(self) -> PolygonSpec:
        check_polygon(self.vertices)
        return self


class RallyPoint(BaseModel):
    """A safe landing point kept from a `.plan` file (written back by `export-plan`); `alt_m`
    above the home, as QGC's rally points of file version 2."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    x_m: _Coord
    y_m: _Coord
    alt_m: Annotated[float, Field(strict=True, ge=-1_000.0, le=10_000.0, allow_inf_nan=False)] = 0.0
