"""The mission `swarmctl init` writes from the vehicles it heard (pure: text in, text out).

The origin and the base station are the vehicles' launch point (the mean of their homes), the
area a rectangle centred on it (given, or a default square whose every node a chain of this fleet
reaches), one flight layer per vehicle under `flight.max_altitude_m`, and a radio
range at least the one those layers need for two grid steps of reach in 3-D. Every choice is
written next to its value as a comment, for the operator to change.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import yaml

from ..core.link_reach import Radios, default_margin_m, planning_range_m, range_for_reach_m
from ..mission import PX4_SITL_HOME
from ..world import parse_world

__all__ = ["Found", "mission_text", "plan_mission_text", "template_text", "px4_sitl_fleet", "layers",
           "radio_range_m"]

SPACING_M = 5.0
ALTITUDE_M = 10.0
LAYER_SPACING_M = 2.0
MAX_ALTITUDE_M = 120.0  # flight.max_altitude_m's default (and the common legal ceiling, 400 ft)
ARRIVE_TOLERANCE_M = 1.0
DEFAULT_RANGE_M = 30.0  # comm.range_m's default


@dataclass(frozen=True)
class Found:
    """One vehicle to fly: its port, sysid and where it stands (lat, lon, alt AMSL)."""

    port: int
    sysid: int
    launch_deg_m: tuple[float, float, float]


def layers(n: int) -> tuple[float, float]:
    """(altitude_m, layer_spacing_m): 2 m apart from 10 m, closer when n layers would not fit
    under the ceiling."""
    if n <= 1:
        return ALTITUDE_M, LAYER_SPACING_M
    spacing = min(LAYER_SPACING_M, (MAX_ALTITUDE_M - ALTITUDE_M) / (n - 1))
    return ALTITUDE_M, math.floor(spacing * 100) / 100


def _radios(n: int, range_m: float) -> Radios:
    alt, spacing = layers(n)
    return Radios(range_m, "3d", 0.0, alt, spacing, n, default_margin_m(ARRIVE_TOLERANCE_M))


def radio_range_m(n: int) -> float:
    """The default range, or the one whose 3-D reach is two grid steps over these layers."""
    need = range_for_reach_m(_radios(n, DEFAULT_RANGE_M), 2 * SPACING_M)
    return max(DEFAULT_RANGE_M, math.ceil(need))


def _centre(found: list[Found]) -> tuple[float, float, float]:
    pts = [f.launch_deg_m for f in found]
    return tuple(sum(p[i] for p in pts) / len(pts) for i in range(3))  # type: ignore[return-value]


def _flow(value: Any) -> str:
    return yaml.safe_dump(value, default_flow_style=True, width=10_000).strip()


def _uav_lines(found: list[Found]) -> list[str]:
    return [f'  - {{id: uav{i + 1}, sysid: {f.sysid}, url: "udpin://0.0.0.0:{f.port}"}}' for i, f in enumerate(found)]


def _common(found: list[Found], name: str, area: dict[str, Any], origin: tuple[float, float, float],
            base_xy_m: tuple[float, float], extra: list[str], origin_note: str) -> str:
    n = len(found)
    alt, spacing = layers(n)
    rng = radio_range_m(n)
    reach = planning_range_m(_radios(n, rng))
    lat, lon, alt_amsl = origin
    lines = [
        f"name: {name}",
        f"# Local metres: x_m east and y_m north of the origin; {origin_note}.",
        f"origin: {{lat_deg: {lat:.7f}, lon_deg: {lon:.7f}, alt_amsl_m: {alt_amsl:.1f}}}",
        f"area: {_flow(area)}",
        f"grid: {{spacing_m: {SPACING_M:g}}}",
        f"base: {{x_m: {base_xy_m[0]:g}, y_m: {base_xy_m[1]:g}}}",
        *extra,
        f"# Radios: {rng:g} m assumed (set your radios' real range: validate refuses one too short for the",
        f"# layers). Links are judged in 3-D between the base's antenna on the ground and layers {alt:g} to",
        f"# {alt + (n - 1) * spacing:g} m, less a {default_margin_m(ARRIVE_TOLERANCE_M):g} m margin: "
        f"{reach:.1f} m of horizontal reach on the map.",
        f"comm: {{range_m: {rng:g}, base_antenna_m: 0}}",
        "coverage: {beta: 1.0, min_visits: 1}",
        "# reach-cheap: the default (lookahead plans quicker; the chapter's loop is `chapter`, for its tables)",
        "planner: {policy: reach-cheap}",
        "# One entry per vehicle heard: its sysid (PX4's MAV_SYS_ID) and the UDP port it sends to.",
        "uavs:",
        *_uav_lines(found),
        f"# Each UAV flies its own layer (mission order), {spacing:g} m apart from {alt:g} m, the top one under",
        "# max_altitude_m; every home must lie within launch_radius_m of the base (else `run` refuses).",
        f"flight: {{altitude_m: {alt:g}, layer_spacing_m: {spacing:g}, max_altitude_m: {MAX_ALTITUDE_M:g}, "
        f"speed_m_s: 5, arrive_tolerance_m: {ARRIVE_TOLERANCE_M:g}, launch_radius_m: 30}}",
        "safety: {fence: true, fence_action: rtl, link_loss_action: rtl, link_loss_timeout_s: 10}",
    ]
    return "\n".join(lines) + "\n"


def mission_text(found: list[Found], *, source: str, area_m: tuple[float, float] | None = None,
                 name: str = "fleet") -> str:
    """The mission for these vehicles, the area a `area_m` (width, height) rectangle centred on
    the base, or the largest square up to 10 m a vehicle (at most 100 m) whose every node a chain
    of this fleet reaches with a hop to spare."""
    if not found:
        raise ValueError("no vehicle to write a mission for")
    if area_m is not None:
        return _rectangle_text(found, source, area_m, name, "given (--area-m)")
    n = len(found)
    for side in range(min(100, max(20, 10 * n)), 10, -10):
        text = _rectangle_text(found, source, (side, side), name, "the default square")
        if int(parse_world(text).graph.hop_from_base.max()) <= max(1, n - 1):
            return text
    return text


def _rectangle_text(found: list[Found], source: str, area_m: tuple[float, float], name: str, how: str) -> str:
    w, h = area_m
    area = {"polygon": [[-w / 2, -h / 2], [w / 2, -h / 2], [w / 2, h / 2], [-w / 2, h / 2]]}
    head = [f"# Made by `swarmctl init` from {source}.",
            f"# Area: a {w:g} x {h:g} m rectangle centred on the base, {how}; replace it with yours",
            "# (area.width_m / height_m from a corner, or area.polygon), or start from a QGC plan: --plan."]
    return "\n".join(head) + "\n" + _common(found, name, area, _centre(found), (0.0, 0.0), [],
                                              "origin and base: the vehicles' launch point (their homes' mean)")


def plan_mission_text(found: list[Found], plan_data: dict[str, Any], *, source: str) -> str:
    """The mission of a QGC plan (`planfile.import_plan`'s data: area, obstacles, base at the
    planned home) flown by these vehicles."""
    o = plan_data["origin"]
    extra = []
    for key in ("obstacles", "targets"):
        if plan_data.get(key):
            extra.append(f"{key}: {_flow(plan_data[key])}")
    rally = (plan_data.get("safety") or {}).get("rally_points")
    head = [f"# Made by `swarmctl init` from {source}: the area, obstacles and planned home of the plan.",
            "# The origin and the base station are the plan's planned home; the vehicles must stand near it."]
    text = _common(found, plan_data.get("name", "plan"), plan_data["area"],
                   (o["lat_deg"], o["lon_deg"], o.get("alt_amsl_m", 0.0)),
                   (plan_data["base"]["x_m"], plan_data["base"]["y_m"]), extra, "origin: the plan's planned home")
    if rally:
        text = text.replace("safety: {fence: true,", f"safety: {{rally_points: {_flow(rally)}, fence: true,")
    return "\n".join(head) + "\n" + text


def px4_sitl_fleet(home: tuple[float, float, float] | None = None, n: int = 5) -> list[Found]:
    """n vehicles as PX4's multi-vehicle SITL starts them: instance i, MAV_SYS_ID i+1, UDP 14540+i."""
    where = home or (PX4_SITL_HOME.lat_deg, PX4_SITL_HOME.lon_deg, PX4_SITL_HOME.alt_amsl_m)
    return [Found(14540 + i, i + 1, where) for i in range(n)]


def template_text() -> str:
    """A mission to fill in by hand: PX4's multi-vehicle SITL of five at its default home."""
    found = px4_sitl_fleet()
    head = ("# A template made by `swarmctl init` without --discover: five vehicles as PX4's multi-vehicle\n"
            "# SITL starts them (instance i: MAV_SYS_ID i+1, sending to UDP 14540+i) at its default home.\n"
            "# Edit the origin, area and uavs for your vehicles, or run `swarmctl init --discover` with\n"
            "# them running, then `swarmctl doctor MISSION` and `swarmctl validate MISSION`.\n")
    return head + mission_text(found, source="PX4 SITL's conventions", name="template").split("\n", 3)[3]
