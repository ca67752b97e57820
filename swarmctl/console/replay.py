"""The console's page, read-only, over a finished run log: the map with the final visits and
the last round's chain, every UAV where it was last sampled, the run's events. `swarmctl
report` writes it beside its index.html (console.html); no server, nothing to steer."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..report.html import map_data
from ..runlog.reader import Run
from .page import page_html

__all__ = ["replay_data", "write_replay"]

EVENTS_SHOWN = 500


def replay_data(run: Run) -> dict[str, Any]:
    last = run.rounds[-1] if run.rounds else None
    summary = run.summary or {}
    xs = [p[0] for p in run.area]
    ys = [p[1] for p in run.area]
    m = map_data(run.xy_m, run.base, area=run.area, boxes=run.boxes, polygons=run.polygons,
                 targets=run.targets, spacing_m=run.spacing_m)
    m["visits"] = [int(v) for v in run.final_counts()]
    m["bounds_m"] = [min(xs), min(ys), max(xs), max(ys)]
    t_s = summary.get("t_s", last.get("t_s") if last else None)
    status = {"mission": run.name, "t_s": float(t_s or 0.0), "round": len(run.rounds),
              "master": last.get("master") if last else None, "paused": False,
              "ended": summary.get("reason", "the log ends before the run did"),
              "plan": None if last is None else {"round": last.get("round"), "master": last.get("master"),
                                                 "chain": last.get("chain", []),
                                                 "assignment": last.get("assignment", {})},
              "tickets": []}
    roles = run.roles()
    latest: dict[str, dict[str, Any]] = {}
    for sample in run.samples:
        latest[sample["uav"]] = sample
    uavs = []
    for i, u in enumerate(run.uavs):
        s = latest.get(u)
        uavs.append({"uav": u, "role": (roles.get(u) or ["-"])[-1], "state": "-", "layer": i,
                     "layer_alt_m": None if s is None else s.get("alt_m"), "link": "-",
                     "battery_percent": None if s is None else s.get("battery_percent"),
                     "target_node": None if last is None else last.get("assignment", {}).get(u),
                     "released": False,
                     "position_m": None if s is None else [s["x_m"], s["y_m"], s.get("alt_m", 0.0)]})
        if s is None and last is not None and u in last.get("assignment", {}):  # a simulation: at its node
            x, y = run.xy_m[last["assignment"][u]]
            uavs[-1]["position_m"] = [float(x), float(y), 0.0]
    events = [{"type": e.get("kind", "event"), **{k: v for k, v in e.items() if k not in ("type", "kind")}}
              for e in run.events[-EVENTS_SHOWN:]]
    return {"status": status, "uavs": uavs, "map": m, "events": events}


def write_replay(run: Run, path: Path) -> Path:
    path.write_text(page_html(replay_data(run)), encoding="utf-8")
    return path
