"""MAVLink 2 signing as PX4 does it: the codec's rules without sockets, then a pymavlink ground
station over UDP (right key flies; wrong key or unsigned is ignored)."""

from __future__ import annotations

import asyncio
import math
import time

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink

from sitl_stub import Fleet, grid_specs
from sitl_stub.__main__ import build_parser
from sitl_stub.autopilot import Vehicle, VehicleConfig
from sitl_stub.clock import FakeClock
from sitl_stub.wire.codec import Codec
from sitl_stub.wire.messages import Command, Heartbeat, HeartbeatOut
from sitl_stub.wire.signing import signing_ticks
from tests.stub.harness import ORIGIN

KEY = bytes(range(1, 33))
OTHER_KEY = bytes(range(101, 133))


def gcs_mav(key: bytes | None, link_id: int = 0) -> mavlink.MAVLink:
    mav = mavlink.MAVLink(None, srcSystem=245, srcComponent=190)
    if key is not None:
        mav.signing.secret_key = key
        mav.signing.sign_outgoing = True
        mav.signing.link_id = link_id
        mav.signing.timestamp = signing_ticks(time.time())
    return mav


def arm_frame(mav: mavlink.MAVLink) -> bytes:
    data: bytes = mav.command_long_encode(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0).pack(mav)
    return data


def decoded(codec: Codec, frame: bytes) -> list[object]:
    return [r.msg for r in codec.decode_datagram(frame)]


def test_signed_frames_accepted_once_unsigned_and_wrong_key_dropped() -> None:
    codec = Codec(1, signing_key=KEY, unix_s=time.time())
    good = gcs_mav(KEY)
    frame = arm_frame(good)
    assert [type(m) for m in decoded(codec, frame)] == [Command]
    assert decoded(codec, frame) == []  # replayed: same timestamp on the same stream
    assert decoded(codec, arm_frame(gcs_mav(OTHER_KEY))) == []
    assert decoded(codec, arm_frame(gcs_mav(None))) == []
    # PX4's unsigned allowlist: HEARTBEAT (also RADIO_STATUS, ADSB_VEHICLE, COLLISION).
    hb = gcs_mav(None).heartbeat_encode(6, 8, 0, 0, 4).pack(gcs_mav(None))
    assert [type(m) for m in decoded(codec, hb)] == [Heartbeat]
    assert [type(m) for m in decoded(codec, arm_frame(good))] == [Command]  # next timestamp: fine


def test_a_new_stream_more_than_a_minute_old_is_refused() -> None:
    codec = Codec(1, signing_key=KEY, unix_s=time.time())
    stale = gcs_mav(KEY)
    stale.signing.timestamp = signing_ticks(time.time() - 120.0)
    assert decoded(codec, arm_frame(stale)) == []


def test_a_forged_far_future_frame_does_not_lock_out_the_real_sender() -> None:
    codec = Codec(1, signing_key=KEY, unix_s=time.time())
    forger = gcs_mav(OTHER_KEY)
    forger.signing.timestamp = signing_ticks(time.time() + 3600.0)
    assert decoded(codec, arm_frame(forger)) == []
    assert [type(m) for m in decoded(codec, arm_frame(gcs_mav(KEY)))] == [Command]


def test_outgoing_frames_are_signed_with_the_key_and_current_time() -> None:
    codec = Codec(1, signing_key=KEY, unix_s=time.time())
    verifier = gcs_mav(KEY)
    verifier.signing.sign_outgoing = False
    frame = codec.encode(HeartbeatOut(0, 1, 3))
    assert frame[2] & mavlink.MAVLINK_IFLAG_SIGNED and frame[-13] == 0  # link id 0
    assert verifier.decode(bytearray(frame)).get_type() == "HEARTBEAT"
    ts = int.from_bytes(frame[-12:-6], "little")
    assert abs(ts - signing_ticks(time.time())) < 5 * 100_000
    wrong = gcs_mav(OTHER_KEY)
    with pytest.raises(mavlink.MAVError):
        wrong.decode(bytearray(codec.encode(HeartbeatOut(0, 1, 3))))


def test_setup_signing_enables_then_needs_the_key_and_is_refused_armed() -> None:
    v = Vehicle(VehicleConfig(sysid=1, origin=ORIGIN), FakeClock())
    setup = gcs_mav(None)
    v.on_datagram(setup.setup_signing_encode(1, 1, KEY, signing_ticks(time.time())).pack(setup), ("127.0.0.1", 1))
    assert v.codec.signing
    # Now an unsigned SETUP_SIGNING (even to turn signing off) is dropped like any unsigned frame.
    v.on_datagram(setup.setup_signing_encode(1, 1, bytes(32), 0).pack(setup), ("127.0.0.1", 1))
    assert v.codec.signing
    signed = gcs_mav(KEY)
    v.on_datagram(arm_frame(signed), ("127.0.0.1", 1))
    assert v.commander.armed
    v.on_datagram(signed.setup_signing_encode(1, 1, bytes(32), 0).pack(signed), ("127.0.0.1", 1))
    assert v.codec.signing  # refused while armed
    v.commander.disarm()
    v.on_datagram(signed.setup_signing_encode(1, 1, bytes(32), 0).pack(signed), ("127.0.0.1", 1))
    assert not v.codec.signing  # signed, disarmed: signing off


def test_cli_signing_key_option() -> None:
    args = build_parser().parse_args(["--count", "1", "--signing-key", KEY.hex()])
    assert args.signing_key == KEY
    with pytest.raises(SystemExit):
        build_parser().parse_args(["--count", "1", "--signing-key", "abcd"])


# ----- over UDP with a pymavlink ground station ---------------------------------------------


def _fly(port: int, key: bytes | None) -> tuple[int | None, float]:
    """Arm and take off to 5 m; the ARM ACK result (None: no ACK) and the highest altitude seen."""
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=245, source_component=190,
                                      dialect="common")
    try:
        # The first frame teaches mavutil the vehicle's address and switches it to MAVLink 2, which
        # replaces its MAVLink object: set signing up after that.
        assert conn.recv_match(type="HEARTBEAT", blocking=True, timeout=3.0) is not None
        if key is not None:
            conn.setup_signing(key, sign_outgoing=True, initial_timestamp=signing_ticks(time.time()), link_id=0)

        def command(cmd: int, *p: float) -> int | None:
            params = list(p) + [math.nan] * (7 - len(p))
            conn.mav.command_long_send(1, 1, cmd, 0, *params)
            ack = conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=1.0,
                                  condition=f"COMMAND_ACK.command=={cmd}")
            return None if ack is None else int(ack.result)

        arm = command(400, 1)
        command(22)
        top_m = 0.0
        end_s = time.monotonic() + (4.0 if arm is not None else 0.5)
        while time.monotonic() < end_s and top_m <= 2.0:
            m = conn.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=0.3)
            if m is not None:
                top_m = max(top_m, m.relative_alt / 1000.0)
        return arm, top_m
    finally:
        conn.close()


@pytest.mark.parametrize(("gcs_key", "flies"), [(KEY, True), (OTHER_KEY, False), (None, False)])
async def test_pymavlink_gcs_flies_only_with_the_right_key(udp_ports, gcs_key: bytes | None, flies: bool) -> None:
    port = udp_ports(1)[0]
    specs = [s.__class__(**{**s.__dict__, "signing_key": KEY}) for s in grid_specs(1, base_port=port)]
    async with Fleet(specs, speed_factor=5.0) as fleet:
        arm, top_m = await asyncio.to_thread(_fly, port, gcs_key)
        if flies:
            assert arm == 0 and top_m > 2.0 and fleet.state(1).armed
        else:
            # Its frames are dropped before parsing: no ACK, nothing moves. (With a wrong key the
            # ground station cannot even read the vehicle's signed replies.)
            assert arm is None and top_m == 0.0 and not fleet.state(1).armed
