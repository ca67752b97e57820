"""MAVLink 2 message signing as PX4 does it (PX4 main, 2026: PR #25284 and its follow-ups;
`src/modules/mavlink/mavlink_sign_control.cpp`, docs `mavlink/message_signing.md`).

- No key: signing off; frames go out unsigned and everything is accepted (signed or not).
- With a key: every outgoing MAVLink 2 frame is signed; an incoming frame that is unsigned, signed
  with another key, or replayed is dropped, except the unsigned allowlist below.
- Replay rule (MAVLink signing spec, as the MAVLink libraries implement it): per stream
  (link id, sysid, compid) each timestamp must be larger than the last accepted one; a stream
  seen for the first time is accepted if its timestamp is at most one minute (6,000,000 ticks of
  10 us) behind the vehicle's own timestamp.
- Timestamps count 10 us ticks since 2015-01-01 00:00 UTC. The vehicle's own timestamp starts at
  the current time, never falls behind the clock, and is raised to every accepted frame's.
- SETUP_SIGNING (key change) is applied only when disarmed and addressed to the vehicle (or
  broadcast); with a key active it must itself be correctly signed (an unsigned one is dropped
  like any other unsigned frame). All-zero key with timestamp 0 turns signing off.
- PX4 signs on its MAVLink instance's link id; the stub has one link per vehicle: link id 0.

This module holds the rules; `codec.py` wires them into pymavlink's own signing support.
"""

from __future__ import annotations

SIGNING_KEY_LEN = 32
SIGNING_LINK_ID = 0
_EPOCH_2015_UNIX_S = 1420070400
TICKS_PER_S = 100_000
NEW_STREAM_MAX_BEHIND_TICKS = 6_000_000

# mavlink_sign_control.cpp / message_signing.md "Unsigned Message Allowlist".
UNSIGNED_ALLOWED_MSG_IDS = frozenset({0, 109, 246, 247})  # HEARTBEAT, RADIO_STATUS, ADSB_VEHICLE, COLLISION


def signing_ticks(unix_s: float) -> int:
    """A signing timestamp: 10 us ticks since 2015-01-01 UTC."""
    return max(0, int((unix_s - _EPOCH_2015_UNIX_S) * TICKS_PER_S))


def check_key(key: bytes | None) -> bytes | None:
    """The key as given, None for no key; ValueError unless 32 bytes. All zeros means no key."""
    if key is None:
        return None
    key = bytes(key)
    if len(key) != SIGNING_KEY_LEN:
        raise ValueError(f"signing_key must be {SIGNING_KEY_LEN} bytes, got {len(key)}")
    return None if not any(key) else key


def parse_hex_key(text: str) -> bytes:
    """A key from 64 hex digits (the CLI's --signing-key)."""
    try:
        key = bytes.fromhex(text.strip())
    except ValueError:
        raise ValueError("signing key: expected 64 hex digits") from None
    if len(key) != SIGNING_KEY_LEN:
        raise ValueError(f"signing key: expected 64 hex digits, got {len(text.strip())}")
    return key
