"""The mission's coverage goal and the fleet's batteries: the `coverage` and `fleet` sections.

`coverage.mode` says when a run is done: `visits` (the chapter's goal: every coverage target
`min_visits` times) or `patrol` (long-term patrolling, the chapter's R1: the run goes on until
`duration_s`, `--duration`, the round cap or Ctrl-C, and is judged by idleness, the time since
each node was last visited). `revisit_s` is a required revisit period: one number for the whole
area, or regions, each a polygon with its own period (a region without a polygon is the rest of
the area; a node inside several polygons takes the shortest period).

`fleet.endurance_s` is the hover time on a full battery (a UAV's own `endurance_s` overrides it);
without either a UAV's battery is not modelled offline. At the base a UAV gets a fresh battery
after `swap_s` on the ground, or charges from empty to full in `charge_s`. `rotation` says when
each UAV leaves for it (`core.rotation`): `joint` at the battery threshold alone; `spread` (one at
a time, evenly over a battery's flight) or `surplus` (the UAVs beyond what the chain to the
farthest target needs, in waves a trip apart) earlier; `auto` spread when the fleet keeps the
farthest target's chain up on average through the trips, else joint.

Kept out of mission.py so that module stays one idea (the file's schema and its cross checks);
mission.py imports these models into its `Mission`.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

__all__ = ["Coverage", "RevisitRegion", "Fleet", "DAY_S", "MAX_REGIONS"]

DAY_S = 86_400.0  # as mission.DAY_S: durations up to a day
MAP_M = 100_000.0  # as mission.MAP_M
MAX_REGIONS = 100
MAX_VERTICES = 1_000


def _f(*, gt: float | None = None, ge: float | None = None, le: float) -> Any:
    return Field(strict=True, gt=gt, ge=ge, le=le, allow_inf_nan=False)


Coord = Annotated[float, _f(ge=-MAP_M, le=MAP_M)]
PositiveDuration = Annotated[float, _f(gt=0, le=DAY_S)]
Duration = Annotated[float, _f(ge=0, le=DAY_S)]


class _Model(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class RevisitRegion(_Model):
    polygon: Annotated[tuple[tuple[Coord, Coord], ...], Field(max_length=MAX_VERTICES)] | None = None
    revisit_s: PositiveDuration

    @model_validator(mode="after")
    def _enough_vertices(self) -> RevisitRegion:
        if self.polygon is not None and len(self.polygon) < 3:
            raise ValueError("a polygon needs at least 3 [x_m, y_m] vertices")
        return self


class Coverage(_Model):
    beta: Annotated[float, _f(ge=0, le=1e6)] = 1.0
    min_visits: Annotated[int, Field(strict=True, ge=1, le=1_000_000)] = 1
    normalise: Annotated[bool, Field(strict=True)] = False
    window_rounds: Annotated[int, Field(strict=True, ge=1, le=1_000_000)] | None = None
    mode: Literal["visits", "patrol"] = "visits"
    duration_s: PositiveDuration | None = None  # mission seconds; a time limit in visits mode too
    # one number (the whole area) or regions; a number is stored as one region without a polygon
    revisit_s: Annotated[tuple[RevisitRegion, ...], Field(max_length=MAX_REGIONS)] | None = None

    @field_validator("revisit_s", mode="before")
    @classmethod
    def _number_or_regions(cls, v: Any) -> Any:
        if v is None or isinstance(v, list | tuple):
            return v
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise ValueError("must be seconds, or a list of regions [{polygon: [[x_m, y_m], ...], revisit_s: S}]")
        if not math.isfinite(v) or not 0 < v <= DAY_S:
            raise ValueError(f"{v} s is no revisit period: seconds > 0 and <= {DAY_S:g}")
        return [{"revisit_s": float(v)}]

    @field_validator("revisit_s", mode="after")
    @classmethod
    def _one_rest(cls, v: tuple[RevisitRegion, ...] | None) -> tuple[RevisitRegion, ...] | None:
        if len([r for r in v or () if r.polygon is None]) > 1:
            raise ValueError("more than one region without a polygon (at most one: it is the rest of the area)")
        return v


class Fleet(_Model):
    endurance_s: PositiveDuration | None = None  # hover time on a full battery; per-UAV override
    swap_s: Duration = 60.0  # on the ground at the base until the fresh battery is in
    charge_s: PositiveDuration | None = None  # instead of a swap: empty to full on a charger
    rotation: Literal["auto", "joint", "surplus", "spread"] = "auto"  # when each UAV leaves (core.rotation)

    @model_validator(mode="after")
    def _swap_or_charge(self) -> Fleet:
        if self.charge_s is not None and "swap_s" in self.model_fields_set:
            raise ValueError("give swap_s (a battery swap) or charge_s (a charger), not both")
        return self
