"""Who may speak for a UAV on its port: the source it proved itself with, and nobody else.

MAVSDK merges systems by sysid across connections and trusts whatever arrives, so anyone who can
reach a UAV's port could impersonate it (its commands go to the impostor), forge a refusal, or
flood the port with made-up systems. A `PortPin` sits in front of MAVSDK on each UAV's port:

- until pinned, nothing passes; the first autopilot HEARTBEAT (component 1, not a ground
  station) with the UAV's sysid pins the source (address, port) it came from;
- once pinned, datagrams from any other source are dropped before they are even parsed (a flood
  costs an address comparison), and from the pinned source only the UAV's own sysid passes;
- a pinned source that has been silent for `REPIN_SILENCE_S` may be replaced by a new one that
  proves itself the same way (a vehicle or simulator restarted on a new port); that is reported.

Everything dropped is counted and reported, at most once per `REPORT_EVERY_S` per kind.
`split_frames` cuts a datagram into MAVLink 1 / 2 frames by their headers alone (no CRC: MAVSDK
checks that), cheaply enough to run on every datagram of a hundred vehicles.
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["FrameInfo", "PortPin", "Alert", "split_frames", "REPIN_SILENCE_S", "REPORT_EVERY_S"]

REPIN_SILENCE_S = 5.0  # wall seconds: longer than MAVSDK's 3 s link timeout
REPORT_EVERY_S = 10.0
Address = tuple[str, int]


@dataclass(frozen=True)
class FrameInfo:
    sysid: int
    compid: int
    autopilot_heartbeat: bool  # a HEARTBEAT from a vehicle (not MAV_TYPE_GCS)
    raw: bytes


_V1, _V2 = 0xFE, 0xFD
_GCS_TYPE = 6  # MAV_TYPE_GCS


def split_frames(data: bytes) -> list[FrameInfo]:
    """The frames in one datagram; bytes that are no frame start are skipped."""
    out: list[FrameInfo] = []
    i, n = 0, len(data)
    while i < n:
        magic = data[i]
        if magic == _V2 and i + 10 <= n:
            length, incompat = data[i + 1], data[i + 2]
            end = i + 10 + length + 2 + (13 if incompat & 0x01 else 0)
            sysid, compid = data[i + 5], data[i + 6]
            msgid = data[i + 7] | data[i + 8] << 8 | data[i + 9] << 16
            payload = data[i + 10:i + 10 + length]
        elif magic == _V1 and i + 6 <= n:
            length = data[i + 1]
            end = i + 6 + length + 2
            sysid, compid, msgid = data[i + 3], data[i + 4], data[i + 5]
            payload = data[i + 6:i + 6 + length]
        else:
            i += 1
            continue
        if end > n:
            i += 1  # a torn frame: look for the next start inside it
            continue
        # HEARTBEAT: custom_mode (4 bytes), then type; MAVLink 2 trims trailing zero bytes
        mav_type = payload[4] if len(payload) > 4 else 0
        out.append(FrameInfo(sysid, compid, msgid == 0 and mav_type != _GCS_TYPE, bytes(data[i:end])))
        i = end
    return out


@dataclass(frozen=True)
class Alert:
    kind: str  # pinned, repinned, foreign_source, foreign_sysid; with signing: unsigned, bad_signature, replayed, stale
    source: Address
    sysid: int | None
    dropped: int  # datagrams (foreign_source) or frames (foreign_sysid) since the last report


@dataclass
class PortPin:
    sysid: int
    pinned: Address | None = None
    last_heard_s: float = -1e18
    _dropped: dict[tuple[str, Address, int | None], int] = field(default_factory=dict)
    _reported_s: dict[str, float] = field(default_factory=dict)

    def screens_out(self, source: Address, now_s: float) -> bool:
        """The cheap first look: True when a datagram from `source` is to be dropped unparsed
        (a source other than the pinned one, while the pinned one is alive)."""
        if self.pinned is None or source == self.pinned:
            return False
        if now_s - self.last_heard_s >= REPIN_SILENCE_S:
            return False  # the pinned source went quiet: a newcomer may prove itself
        self.count("foreign_source", source, None, 1)
        return True

    def admit_alone(self, source: Address, data: bytes, now_s: float) -> tuple[bytes, list[Alert]] | None:
        """`admit(source, split_frames(data), now_s)` without the split, for what nearly every
        datagram is: one unsigned MAVLink 2 frame of the pinned UAV from its pinned source,
        alone in the datagram (as PX4 and the stub send most of theirs); None for anything else,
        which goes the long way. At 250 UAVs the guards pass some 3,600 such datagrams a second."""
        if source != self.pinned or len(data) < 12 or data[0] != _V2 or data[2] & 0x01 \
                or len(data) != 12 + data[1] or data[5] != self.sysid:
            return None
        self.last_heard_s = now_s
        return data, self.reports(now_s) if self._dropped else []

    def admit(self, source: Address, frames: list[FrameInfo], now_s: float) -> tuple[bytes, list[Alert]]:
        """The bytes to pass on to MAVSDK from one datagram (possibly none), and what to report."""
        alerts: list[Alert] = []
        if source != self.pinned:
            proof = any(f.sysid == self.sysid and f.compid == 1 and f.autopilot_heartbeat for f in frames)
            if not proof:
                if any(f.sysid != self.sysid for f in frames):
                    self.count("foreign_sysid", source, next(f.sysid for f in frames if f.sysid != self.sysid), 1)
                return b"", self.reports(now_s)
            kind = "pinned" if self.pinned is None else "repinned"
            self.pinned = source
            alerts.append(Alert(kind, source, self.sysid, 0))
        self.last_heard_s = now_s
        keep = [f.raw for f in frames if f.sysid == self.sysid]
        foreign = [f for f in frames if f.sysid != self.sysid]
        if foreign:
            self.count("foreign_sysid", source, foreign[0].sysid, len(foreign))
        return b"".join(keep), alerts + self.reports(now_s)

    def count(self, kind: str, source: Address, sysid: int | None, n: int) -> None:
        key = (kind, source, sysid)
        self._dropped[key] = self._dropped.get(key, 0) + n

    def reports(self, now_s: float) -> list[Alert]:
        """Drops counted since the last report, once `REPORT_EVERY_S` has passed (the first at once)."""
        out = []
        for (kind, source, sysid), n in list(self._dropped.items()):
            if now_s - self._reported_s.get(kind, -1e18) >= REPORT_EVERY_S:
                out.append(Alert(kind, source, sysid, n))
                del self._dropped[(kind, source, sysid)]
        for a in out:
            self._reported_s[a.kind] = now_s
        return out
