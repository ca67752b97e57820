"""The vehicle's stored mission, geofence and rally lists (PX4's dataman), which the mission
protocol fills (mission_protocol.py) and the navigator flies by (navigator.py)."""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass, field

from ..wire.mission_messages import MissionItem, MissionType


@dataclass
class MissionStore:
    """The vehicle's three lists. `version` moves on every change (the executor watches it)."""

    lists: dict[MissionType, list[MissionItem]] = field(
        default_factory=lambda: {t: [] for t in (MissionType.MISSION, MissionType.FENCE, MissionType.RALLY)}
    )
    version: int = 0

    def replace(self, mission_type: MissionType, items: list[MissionItem]) -> None:
        self.lists[mission_type] = list(items)
        self.version += 1

    def opaque_id(self, mission_type: MissionType) -> int:
        """A checksum of the list (0 when empty), like PX4's mission / fence / rally ids."""
        items = self.lists[mission_type]
        if not items:
            return 0
        crc = 0
        for it in items:
            crc = zlib.crc32(struct.pack("<HHB4fiif", it.command, it.frame, it.autocontinue,
                                         it.p1, it.p2, it.p3, it.p4, it.x, it.y, it.z), crc)
        return crc or 1
