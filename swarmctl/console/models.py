"""The bodies the console accepts and the answers it gives: bounded pydantic models, so a
malformed or absurd request is a 422 with the reason before it reaches the swarm."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

__all__ = ["TargetBody", "Accepted", "Ticket", "MAX_BODY_BYTES", "UavCall", "UAV_CALLS", "Status", "Plan",
           "Uav", "MapView"]

MAX_BODY_BYTES = 4096  # the largest body is a few numbers; more is refused (413) unread
UavCall = Literal["busy", "free", "release", "add"]
UAV_CALLS: tuple[UavCall, ...] = ("busy", "free", "release", "add")

_STRICT = ConfigDict(extra="forbid", allow_inf_nan=False, strict=True)


class TargetBody(BaseModel):
    """The master's next target: exactly one of a node, a local point (metres east and north of
    the mission origin) or a WGS84 point."""

    model_config = _STRICT

    node: int | None = Field(None, ge=0, le=1_000_000)
    x_m: float | None = Field(None, ge=-1e6, le=1e6)
    y_m: float | None = Field(None, ge=-1e6, le=1e6)
    lat_deg: float | None = Field(None, ge=-90, le=90)
    lon_deg: float | None = Field(None, ge=-180, le=180)

    @model_validator(mode="after")
    def _one_form(self) -> TargetBody:
        forms = [self.node is not None,
                 self.x_m is not None or self.y_m is not None,
                 self.lat_deg is not None or self.lon_deg is not None]
        if sum(forms) != 1:
            raise ValueError("give exactly one of: node; x_m and y_m; lat_deg and lon_deg")
        if forms[1] and (self.x_m is None or self.y_m is None):
            raise ValueError("a local point needs both x_m and y_m")
        if forms[2] and (self.lat_deg is None or self.lon_deg is None):
            raise ValueError("a WGS84 point needs both lat_deg and lon_deg")
        return self


class Ticket(BaseModel):
    """One operator call: queued when accepted, applied when the round loop has applied it."""

    id: int
    call: str  # target, busy, free, release, add, pause, resume, abort
    uav: str | None = None
    node: int | None = None
    state: Literal["queued", "applied"] = "queued"
    queued_t_s: float
    applied_t_s: float | None = None


class Accepted(BaseModel):
    ticket: Ticket


# --- what the GET routes answer (the OpenAPI document describes them) ---------------------------
class Plan(BaseModel):
    round: int | None
    master: str | None
    chain: list[int]
    assignment: dict[str, int]


class Status(BaseModel):
    mission: str
    t_s: float  # mission seconds since the run started
    round: int
    master: str | None
    paused: bool
    ended: str | None  # the end reason once the run has ended
    plan: Plan | None  # the round under way (or the last one)
    tickets: list[Ticket]


class Uav(BaseModel):
    uav: str
    role: str  # master, relay, spare, idle, busy, missing, left, ...
    state: str  # the planner's state: active, busy, low, missing, ...
    layer: int  # 0-based altitude layer
    layer_alt_m: float | None  # its height above the launch ground
    link: str  # ok or why not
    battery_percent: float | None
    target_node: int | None
    released: bool
    position_m: list[float] | None  # east, north of the origin and height above home


class MapView(BaseModel):
    nodes: list[list[float]]  # [x_m, y_m] per node
    base: int
    area: list[list[float]]  # the outline's corners
    boxes: list[list[float]]  # [x_m, y_m, width_m, height_m]
    polygons: list[list[list[float]]]
    targets: list[int]
    spacing: float  # metres between nodes
    visits: list[int]  # per node
    bounds_m: list[float]  # min x, min y, max x, max y
