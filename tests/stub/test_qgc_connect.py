"""QGroundControl's connect sequence (and what MAVProxy's wp / param modules send) replayed with
pymavlink over UDP: HEARTBEAT, AUTOPILOT_VERSION, the whole parameter list, then the mission,
fence and rally downloads; then a MAVProxy-style float MISSION_ITEM upload ("wp load") and list.

MAVProxy itself is not run here (it is not a dependency of the project); this replays the
messages its `param fetch`, `arm throttle`, `mode` and `wp load / wp list` commands send."""

from __future__ import annotations

import asyncio

from pymavlink.dialects.v20 import common as mavlink

from sitl_stub import Fleet, grid_specs
from sitl_stub.vehicle.param_table import PX4_PARAMS
from tests.stub.test_pymavlink_gcs import MavutilGcs

HOME = (47.397742, 8.545594, 488.0)


def _qgc_sequence(gcs: MavutilGcs) -> None:
    hb = gcs.recv("HEARTBEAT", 3.0)
    assert hb.get_srcComponent() == 1 and hb.type == 2
    gcs.heartbeat()
    # AUTOPILOT_VERSION: QGC asks with REQUEST_MESSAGE (older: REQUEST_AUTOPILOT_CAPABILITIES).
    gcs.conn.mav.command_long_send(1, 1, 512, 0, 148, 0, 0, 0, 0, 0, 0)
    av = gcs.recv("AUTOPILOT_VERSION", 3.0)
    # PX4 does not set PARAM_ENCODE_BYTEWISE (QGC knows PX4 encodes bytewise): the stub neither
    for cap in ("MISSION_INT", "MISSION_FENCE", "MISSION_RALLY", "FTP", "COMMAND_INT", "MAVLINK2"):
        assert av.capabilities & getattr(mavlink, f"MAV_PROTOCOL_CAPABILITY_{cap}"), cap
    # The whole parameter list, counted by index.
    gcs.conn.mav.param_request_list_send(1, 1)
    seen: dict[int, str] = {}
    while len(seen) < len(PX4_PARAMS):
        pv = gcs.recv("PARAM_VALUE", 3.0)
        assert pv.param_count == len(PX4_PARAMS)
        seen[pv.param_index] = pv.param_id
    assert seen[0] == PX4_PARAMS[0].name == min(seen.values()) and "SYS_AUTOSTART" in seen.values()  # PX4's order
    # Mission, fence, rally downloads (all empty at boot).
    for mission_type in (0, 1, 2):
        gcs.conn.mav.mission_request_list_send(1, 1, mission_type)
        count = gcs.recv("MISSION_COUNT", 3.0, lambda m, t=mission_type: m.mission_type == t)
        assert count.count == 0


def _mavproxy_style(gcs: MavutilGcs) -> None:
    # "mode GUIDED"-style changes are PX4 custom modes here: POSCTL, then AUTO.LOITER.
    assert gcs.command(1, 176, 1, 3, 0) == 0
    gcs.recv("HEARTBEAT", 3.0, lambda m: m.custom_mode == 3 << 16)
    assert gcs.command(1, 176, 1, 4, 3) == 0
    assert gcs.command(1, 400, 1) == 0  # "arm throttle"
    gcs.recv("HEARTBEAT", 3.0, lambda m: m.base_mode & 128)
    # "wp load": MISSION_COUNT then float MISSION_ITEMs, answering MISSION_REQUESTs.
    points = [(HOME[0] + 1e-4 * i, HOME[1], 10.0) for i in range(3)]
    gcs.conn.mav.mission_count_send(1, 1, len(points), 0)
    for _ in points:
        req = gcs.recv("MISSION_REQUEST_INT", 3.0)
        lat, lon, alt = points[req.seq]
        gcs.conn.mav.mission_item_send(1, 1, req.seq, 3, 16, 0, 1, 0, 0, 0, 0, lat, lon, alt, 0)
        if req.seq == 0:
            # After the first float item PX4 answers in kind: the following requests are MISSION_REQUEST.
            break
    for seq in (1, 2):
        req = gcs.recv("MISSION_REQUEST", 3.0)
        assert req.seq == seq
        lat, lon, alt = points[seq]
        gcs.conn.mav.mission_item_send(1, 1, seq, 3, 16, 0, 1, 0, 0, 0, 0, lat, lon, alt, 0)
    assert gcs.recv("MISSION_ACK", 3.0).type == 0
    # "wp list": legacy MISSION_REQUEST gets float MISSION_ITEMs back.
    gcs.conn.mav.mission_request_list_send(1, 1, 0)
    assert gcs.recv("MISSION_COUNT", 3.0).count == 3
    for seq in range(3):
        gcs.conn.mav.mission_request_send(1, 1, seq, 0)
        item = gcs.recv("MISSION_ITEM", 3.0, lambda m, s=seq: m.seq == s)
        # float32 degrees: about 0.4 m of resolution at this latitude, why MISSION_ITEM_INT exists
        assert abs(item.x - points[seq][0]) < 1e-5 and abs(item.z - 10.0) < 1e-4
    gcs.conn.mav.mission_ack_send(1, 1, 0, 0)
    assert gcs.command(1, 400, 0) == 0


async def test_qgc_connect_sequence_and_mavproxy_commands(udp_ports) -> None:  # type: ignore[no-untyped-def]
    (port,) = udp_ports(1)
    async with Fleet(grid_specs(1, base_port=port, home=HOME), speed_factor=1.0):
        loop = asyncio.get_running_loop()

        def run() -> None:
            gcs = MavutilGcs(port)
            try:
                _qgc_sequence(gcs)
                _mavproxy_style(gcs)
            finally:
                gcs.close()

        await asyncio.wait_for(loop.run_in_executor(None, run), 60.0)
