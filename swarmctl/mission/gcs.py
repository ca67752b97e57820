"""The mission's `gcs` key: a ground station (QGroundControl) shown the swarm.

    gcs: {url: "udpout://127.0.0.1:14550", allow_commands: false}

Checked like every mission key (mission.py reports the lines); control/gcs.py does the showing.
"""

from __future__ import annotations

from typing import Annotated
from urllib.parse import urlsplit

from pydantic import BaseModel, ConfigDict, Field, field_validator

__all__ = ["Gcs", "gcs_problem"]


class Gcs(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    url: Annotated[str, Field(min_length=1)]
    allow_commands: Annotated[bool, Field(strict=True)] = False  # false: it sees everything, commands nothing

    @field_validator("url")
    @classmethod
    def _udp(cls, url: str) -> str:
        if not url.startswith(("udpout://", "udpin://")):
            raise ValueError(f"{url!r} is no UDP URL (udpout://HOST:PORT, QGroundControl's is "
                             "udpout://127.0.0.1:14550, or udpin://HOST:PORT)")
        return url


def gcs_problem(url: str, uav_ports: dict[int, str]) -> str | None:
    """Why a ground station's URL cannot be opened beside the UAVs' `udpin` ports (UAV id by port)."""
    try:
        port = urlsplit(url).port
    except ValueError:
        return f"{url!r} has no valid port {url.rpartition(':')[2]!r} (scheme://host:port, port 1..65535)"
    if port is None or not 1 <= port <= 65535:
        return f"{url!r} has no port (scheme://host:port, port 1..65535)"
    if port in uav_ports and urlsplit(url).hostname in ("127.0.0.1", "localhost", "0.0.0.0"):
        return (f"port {port} is already used by UAV {uav_ports[port]!r} (the ground station needs a port of "
                "its own; QGroundControl's is 14550)")
    return None
