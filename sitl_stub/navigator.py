"""The commander's link to MISSION mode and the geofence: what the commander asks each tick.

Kept apart from `commander.py` so each module holds one idea: the commander owns modes and
failsafes, `mission_exec.py` walks the mission, `geofence.py` tells inside from outside; this
module holds the two for one vehicle and the GF_ACTION reaction table.
"""

from __future__ import annotations

from .failsafe import Reaction
from .geo import GeoOrigin
from .geofence import Breach, Geofence, GfAction
from .mission_exec import MissionRunner, MissionState
from .mission_messages import MissionCurrent, MissionType
from .mission_protocol import MissionStore

GF_REACTIONS: dict[GfAction, Reaction] = {
    GfAction.NONE: Reaction.NONE,
    GfAction.WARN: Reaction.NONE,
    GfAction.HOLD: Reaction.HOLD,
    GfAction.RETURN: Reaction.RETURN,
    GfAction.LAND: Reaction.LAND,
}


class Navigator:
    def __init__(self, origin: GeoOrigin) -> None:
        self.store = MissionStore()
        self.runner = MissionRunner(origin)
        self.geofence = Geofence(origin)

    def sync(self) -> bool:
        """Pick up uploads; True if the mission changed."""
        self.geofence.load(self.store.lists[MissionType.FENCE], self.store.version)
        return self.runner.load(self.store.lists[MissionType.MISSION], self.store.version)

    def check_fence(self, pos_m: tuple[float, float, float], home_m: tuple[float, float, float],
                    max_hor_m: float, max_ver_m: float, sim_s: float) -> tuple[Breach | None, bool, str | None]:
        breach = self.geofence.check(pos_m, home_m, max_hor_m, max_ver_m)
        new, text = self.geofence.update(breach, sim_s)
        return breach, new, text

    def mission_current(self, in_mission_mode: bool) -> MissionCurrent:
        r = self.runner
        total = len(r.items)
        state = r.state if total else MissionState.NO_MISSION
        # MISSION_CURRENT.mission_mode: 1 in mission mode, 2 suspended (not in mission mode).
        return MissionCurrent(r.current if total else 0, total, int(state), 1 if in_mission_mode else 2,
                              self.store.opaque_id(MissionType.MISSION), self.store.opaque_id(MissionType.FENCE),
                              self.store.opaque_id(MissionType.RALLY))
