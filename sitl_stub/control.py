"""Out-of-process fault injection: a UDP channel of JSON requests, one per datagram.

    {"op": "fault", "sysid": 2, "kind": "link_loss", "duration_s": 30, "direction": "uplink"}
    {"op": "fault", "sysid": 2, "kind": "battery", "percent": 12, "at_s": 120}   # scheduled
    {"op": "clear", "sysid": 2, "kind": "link_loss"}
    {"op": "state"}                      # every vehicle's true state; {"op": "state", "sysid": 2}

Each request gets one JSON reply datagram: {"ok": true, ...} or {"ok": false, "error": "..."}.
"kind" alone implies op "fault". Times are mission (simulated) seconds, as in the Fleet API.
Bound to 127.0.0.1 only: anyone who can reach it can crash the fleet.
"""

from __future__ import annotations

import asyncio
import json
from dataclasses import asdict
from typing import Any

from .autopilot import VehicleTruth
from .fleet import Fleet


def truth_to_json(truth: VehicleTruth) -> dict[str, Any]:
    data = asdict(truth)
    data["mode"] = truth.mode.name
    data["landed_state"] = truth.landed_state.name
    return data


def handle_request(fleet: Fleet, request: Any) -> dict[str, Any]:
    """Apply one request to the fleet; never raises."""
    try:
        if not isinstance(request, dict):
            raise ValueError("a request is a JSON object")
        op = request.get("op", "fault" if "kind" in request else None)
        fields = {k: v for k, v in request.items() if k != "op"}
        if op == "fault":
            if "at_s" in fields:
                fault = fleet.schedule(fields)
                return {"ok": True, "scheduled_at_s": fault.at_s}
            fault = fleet.schedule({**fields, "at_s": fleet.mission_time_s()})
            return {"ok": True, "at_s": fault.at_s}
        if op == "clear":
            fleet.clear(int(fields["sysid"]), str(fields["kind"]))
            return {"ok": True}
        if op == "state":
            if "sysid" in fields:
                return {"ok": True, "vehicle": truth_to_json(fleet.state(int(fields["sysid"])))}
            vehicles = [truth_to_json(t) for t in fleet.states()]
            return {"ok": True, "mission_time_s": fleet.mission_time_s(), "vehicles": vehicles}
        raise ValueError(f"unknown op {op!r}; expected fault, clear or state")
    except (KeyError, TypeError, ValueError) as exc:
        return {"ok": False, "error": str(exc) or type(exc).__name__}


class ControlChannel(asyncio.DatagramProtocol):
    def __init__(self, fleet: Fleet) -> None:
        self.fleet = fleet
        self._transport: asyncio.DatagramTransport | None = None

    @classmethod
    async def open(cls, fleet: Fleet, port: int, host: str = "127.0.0.1") -> ControlChannel:
        loop = asyncio.get_running_loop()
        _, protocol = await loop.create_datagram_endpoint(lambda: cls(fleet), local_addr=(host, port))
        return protocol

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        self._transport = transport  # type: ignore[assignment]

    def datagram_received(self, data: bytes, addr: tuple[str, int]) -> None:
        try:
            request = json.loads(data.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            reply: dict[str, Any] = {"ok": False, "error": f"not JSON: {exc}"}
        else:
            reply = handle_request(self.fleet, request)
        if self._transport is not None:
            self._transport.sendto(json.dumps(reply).encode("utf-8"), addr)

    def close(self) -> None:
        if self._transport is not None:
            self._transport.close()
