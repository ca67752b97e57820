"""An independent ground station (pymavlink mavutil) and raw MAVLink over real UDP sockets."""

from __future__ import annotations

import asyncio
import math
import socket
import time

from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink

from sitl_stub import Fleet, FlightMode, LandedState, grid_specs
from tests.stub.mavsdk_helpers import distance_m, offset_deg

TAKEOFF, ARM, REPOSITION, SET_MODE = 22, 400, 192, 176


class MavutilGcs:
    """A blocking pymavlink GCS listening where the vehicle sends (like QGC on 14550)."""

    def __init__(self, port: int) -> None:
        self.conn = mavutil.mavlink_connection(
            f"udpin:127.0.0.1:{port}", source_system=255, source_component=190, dialect="common"
        )

    def recv(self, msg_type: str, timeout_s: float, predicate=lambda m: True):  # type: ignore[no-untyped-def]
        end_s = time.monotonic() + timeout_s
        while time.monotonic() < end_s:
            msg = self.conn.recv_match(type=msg_type, blocking=True, timeout=0.2)
            if msg is not None and predicate(msg):
                return msg
        raise AssertionError(f"no {msg_type} matching within {timeout_s} s")

    def heartbeat(self) -> None:
        self.conn.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)

    def command(self, sysid: int, command: int, *params: float) -> int:
        p = list(params) + [0.0] * (7 - len(params))
        self.conn.mav.command_long_send(sysid, 1, command, 0, *p)
        return self.recv("COMMAND_ACK", 3.0, lambda m: m.command == command).result

    def close(self) -> None:
        self.conn.close()


def _blocking_flight(port: int, fleet: Fleet) -> None:
    gcs = MavutilGcs(port)
    try:
        hb = gcs.recv("HEARTBEAT", 3.0)
        assert (hb.type, hb.autopilot, hb.get_srcSystem(), hb.get_srcComponent()) == (2, 12, 1, 1)
        assert hb.base_mode & 1 and hb.custom_mode == 50593792  # AUTO.LOITER
        gcs.conn.target_system, gcs.conn.target_component = 1, 1
        gpi = gcs.recv("GLOBAL_POSITION_INT", 2.0)
        home = fleet.state(1)
        assert abs(gpi.lat / 1e7 - home.lat_deg) < 1e-6 and abs(gpi.alt / 1000 - home.alt_amsl_m) < 0.01
        for name in ("SYS_STATUS", "BATTERY_STATUS", "EXTENDED_SYS_STATE", "GPS_RAW_INT", "ATTITUDE", "HOME_POSITION"):
            gcs.recv(name, 3.0)
        gcs.heartbeat()
        # Params: read one by name.
        gcs.conn.mav.param_request_read_send(1, 1, b"MPC_XY_CRUISE", -1)
        pv = gcs.recv("PARAM_VALUE", 2.0, lambda m: m.param_id == "MPC_XY_CRUISE")
        assert pv.param_value == 5.0 and pv.param_count >= 12
        # Fly: arm, take off (NAV_TAKEOFF with AMSL altitude in p7), reposition via COMMAND_INT.
        assert gcs.command(1, ARM, 1) == 0
        assert gcs.command(1, TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, home.alt_amsl_m + 6.0) == 0
        gcs.recv("GLOBAL_POSITION_INT", 10.0, lambda m: m.relative_alt > 5800)
        target = offset_deg(home.lat_deg, home.lon_deg, 25.0, -15.0)
        gcs.conn.mav.command_int_send(
            1, 1, mavlink.MAV_FRAME_GLOBAL_INT, REPOSITION, 0, 0, -1, 1, 0, math.nan,
            int(target[0] * 1e7), int(target[1] * 1e7), home.alt_amsl_m + 6.0,
        )
        assert gcs.recv("COMMAND_ACK", 3.0, lambda m: m.command == REPOSITION).result == 0
        gcs.recv("GLOBAL_POSITION_INT", 15.0, lambda m: distance_m(m.lat / 1e7, m.lon / 1e7, *target) < 1.0)
        # Land by mode change: AUTO.LAND.
        assert gcs.command(1, SET_MODE, 129, 4, 6) == 0
        gcs.recv("EXTENDED_SYS_STATE", 3.0, lambda m: m.landed_state == 4)
        gcs.recv("HEARTBEAT", 20.0, lambda m: not m.base_mode & 128)  # auto-disarm after touchdown
    finally:
        gcs.close()


async def test_mavutil_ground_station_reads_telemetry_and_flies_a_goto(udp_ports) -> None:
    port = udp_ports(1)[0]
    async with Fleet(grid_specs(1, ports=[port]), speed_factor=10.0) as fleet:
        await asyncio.wait_for(asyncio.to_thread(_blocking_flight, port, fleet), 60)
        t = fleet.state(1)
        assert not t.armed and t.landed_state == LandedState.ON_GROUND and t.mode == FlightMode.LAND


# ----- raw datagrams ---------------------------------------------------------------------------

GCS_MAV = mavlink.MAVLink(None, srcSystem=245, srcComponent=190)


def frame(msg: mavlink.MAVLink_message) -> bytes:
    data = msg.pack(GCS_MAV)
    GCS_MAV.seq = (GCS_MAV.seq + 1) % 256
    return data


def command_long(target: int, command: int, *params: float) -> bytes:
    p = list(params) + [math.nan] * (7 - len(params))
    return frame(GCS_MAV.command_long_encode(target, 1, command, 0, *p))


class RawClient:
    """A plain UDP socket that talks to a vehicle's own port (a `udpout` style client)."""

    def __init__(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)
        self.parser = mavlink.MAVLink(None)

    async def acks(self, window_s: float) -> list[mavlink.MAVLink_command_ack_message]:
        loop = asyncio.get_running_loop()
        found = []
        end_s = time.monotonic() + window_s
        while (left := end_s - time.monotonic()) > 0:
            try:
                data = await asyncio.wait_for(loop.sock_recv(self.sock, 4096), left)
            except TimeoutError:
                break
            for msg in self.parser.parse_buffer(data) or []:
                if msg.get_type() == "COMMAND_ACK":
                    found.append(msg)
        return found

    def send(self, data: bytes, address: tuple[str, int]) -> None:
        self.sock.sendto(data, address)

    def drain(self) -> None:
        """Drop what queued up unread: at PX4's onboard rates a socket left unread for a second
        fills its receive buffer, and the kernel then drops what comes next (an ACK included)."""
        while True:
            try:
                self.sock.recv(4096)
            except BlockingIOError:
                return

    def close(self) -> None:
        self.sock.close()


async def test_commands_for_another_sysid_are_ignored_and_replies_go_to_the_sender(udp_ports) -> None:
    ports = udp_ports(2)
    async with Fleet(grid_specs(2, ports=ports), speed_factor=10.0) as fleet:
        client = RawClient()
        try:
            vehicle1 = fleet.local_address(1)
            # MAVSDK sends every targeted message to every peer: vehicle 1 must drop what is for 2.
            client.send(command_long(2, ARM, 1), vehicle1)
            assert await client.acks(0.7) == []
            assert not fleet.state(1).armed and not fleet.state(2).armed
            client.send(command_long(1, ARM, 1), vehicle1)
            acks = await client.acks(0.7)
            assert [(a.command, a.result, a.get_srcSystem()) for a in acks] == [(ARM, 0, 1)]
            assert acks[0].target_system == 245 and acks[0].target_component == 190
            assert fleet.state(1).armed and not fleet.state(2).armed
        finally:
            client.close()


async def test_retransmitted_command_copies_all_acked_but_acted_once(udp_ports) -> None:
    port = udp_ports(1)[0]
    async with Fleet(grid_specs(1, ports=[port]), speed_factor=10.0) as fleet:
        client = RawClient()
        try:
            address = fleet.local_address(1)
            client.send(command_long(1, ARM, 1), address)
            assert [a.result for a in await client.acks(0.5)] == [0]
            takeoff = command_long(1, TAKEOFF)  # MAVSDK: identical bytes for every copy
            results = []
            for _ in range(4):
                client.send(takeoff, address)
                results.extend(a.result for a in await client.acks(0.5))
            # Had a copy been acted on again, the vehicle (by then climbing) would have refused it.
            assert results == [0, 0, 0, 0]
            assert fleet.state(1).landed_state in (LandedState.TAKEOFF, LandedState.IN_AIR)
            await asyncio.sleep(1.5)
            client.drain()
            client.send(takeoff, address)  # long after: a new command, refused in the air
            assert [a.result for a in await client.acks(0.5)] == [1]
        finally:
            client.close()


async def test_garbage_datagrams_over_udp_do_not_deafen_the_vehicle(udp_ports) -> None:
    port = udp_ports(1)[0]
    async with Fleet(grid_specs(1, ports=[port]), speed_factor=10.0) as fleet:
        client = RawClient()
        try:
            address = fleet.local_address(1)
            valid = command_long(1, ARM, 1)
            junk = [
                b"", b"\xfd", valid[:7], valid[:-3], b"\xfd\xff" + bytes(range(200)), bytes(1400), b"\xfe\x09" * 300
            ]
            bad_crc = bytearray(valid)
            bad_crc[-2] ^= 0x55
            for data in [*junk, bytes(bad_crc)]:
                client.send(data, address)
            assert await client.acks(0.5) == []
            client.send(valid, address)
            assert [a.result for a in await client.acks(0.7)] == [0]
            assert fleet.state(1).armed
        finally:
            client.close()


def _blocking_mission_with_rtl(port: int, fleet: Fleet) -> tuple[list[tuple[int, int, int]], list[int]]:
    """Upload [waypoint, NAV_RETURN_TO_LAUNCH] with the mission protocol, fly it, and collect
    (seq, total, mission_state) of every MISSION_CURRENT and every MISSION_ITEM_REACHED seq until
    the vehicle is back on the ground."""
    gcs = MavutilGcs(port)
    currents: list[tuple[int, int, int]] = []
    reached: list[int] = []
    try:
        gcs.recv("HEARTBEAT", 3.0)
        gcs.heartbeat()
        home = fleet.state(1)
        lat, lon = offset_deg(home.lat_deg, home.lon_deg, 25.0, 0.0)
        items = [(mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 16, int(lat * 1e7), int(lon * 1e7), 8.0),
                 (mavlink.MAV_FRAME_MISSION, 20, 0, 0, 0.0)]
        gcs.conn.mav.mission_count_send(1, 1, len(items), 0)
        for _ in items:
            req = gcs.recv("MISSION_REQUEST_INT", 3.0)
            frame_, cmd, x, y, z = items[req.seq]
            gcs.conn.mav.mission_item_int_send(1, 1, req.seq, frame_, cmd, 0, 1, 0, 0, 0, math.nan, x, y, z, 0)
        assert gcs.recv("MISSION_ACK", 3.0).type == 0
        assert gcs.command(1, ARM, 1) == 0
        assert gcs.command(1, SET_MODE, 129, 4, 4) == 0  # AUTO.MISSION
        end_s = time.monotonic() + 45.0
        while time.monotonic() < end_s:
            msg = gcs.conn.recv_match(type=["MISSION_CURRENT", "MISSION_ITEM_REACHED", "HEARTBEAT"], blocking=True,
                                      timeout=0.2)
            if msg is None:
                continue
            if msg.get_type() == "MISSION_CURRENT":
                currents.append((msg.seq, msg.total, msg.mission_state))
            elif msg.get_type() == "MISSION_ITEM_REACHED":
                reached.append(msg.seq)
            elif msg.get_srcSystem() == 1 and not msg.base_mode & 128 and reached:
                gcs.heartbeat()
                break
            else:
                gcs.heartbeat()
        return currents, reached
    finally:
        gcs.close()


async def test_mission_current_stays_inside_the_list_when_the_mission_hands_over_to_rtl(udp_ports) -> None:
    port = udp_ports(1)[0]
    async with Fleet(grid_specs(1, ports=[port]), speed_factor=10.0) as fleet:
        currents, reached = await asyncio.wait_for(asyncio.to_thread(_blocking_mission_with_rtl, port, fleet), 60)
        assert fleet.state(1).mode == FlightMode.RTL and not fleet.state(1).armed
    assert set(reached) == {0}  # the waypoint; PX4 reports no MISSION_ITEM_REACHED for the RTL item
    assert currents and all(total == 2 and 0 <= seq < total for seq, total, _ in currents)
    assert currents[-1] == (1, 2, 0)  # on the RTL item, in RTL mode: MISSION_STATE_UNKNOWN


def _blocking_arm_after_silence(port: int) -> tuple[int, list[str], int]:
    """A script GCS that heartbeats once and then only sends commands: after COM_DL_LOSS_T the
    vehicle counts the link lost and refuses to arm; heartbeating again lets it arm."""
    gcs = MavutilGcs(port)
    try:
        gcs.recv("HEARTBEAT", 3.0)
        gcs.heartbeat()
        gcs.conn.mav.param_set_send(1, 1, b"COM_DL_LOSS_T", _int_as_float(5), mavlink.MAV_PARAM_TYPE_INT32)
        gcs.recv("PARAM_VALUE", 2.0, lambda m: m.param_id == "COM_DL_LOSS_T")
        gcs.recv("STATUSTEXT", 8.0, lambda m: m.text.startswith("Connection to ground station lost"))
        denied = gcs.command(1, ARM, 1)
        texts = [gcs.recv("STATUSTEXT", 2.0).text for _ in range(2)]
        gcs.heartbeat()
        gcs.recv("STATUSTEXT", 2.0, lambda m: m.text.startswith("Data link regained"))
        return denied, texts, gcs.command(1, ARM, 1)
    finally:
        gcs.close()


def _int_as_float(value: int) -> float:
    import struct
    return float(struct.unpack("<f", struct.pack("<i", value))[0])  # PX4's byte-wise PARAM encoding


async def test_a_lost_gcs_link_blocks_arming_until_the_gcs_heartbeats_again(udp_ports) -> None:
    port = udp_ports(1)[0]
    async with Fleet(grid_specs(1, ports=[port]), speed_factor=10.0) as fleet:
        denied, texts, accepted = await asyncio.wait_for(asyncio.to_thread(_blocking_arm_after_silence, port), 30)
        assert fleet.state(1).armed
    assert denied == mavlink.MAV_RESULT_DENIED and accepted == mavlink.MAV_RESULT_ACCEPTED
    # PX4's texts; the stub sends one STATUSTEXT of at most 50 characters (PX4 chunks longer ones).
    wanted = ["Preflight Fail: No connection to the ground control station",
              "Arming denied: Resolve system health failures first"]
    assert texts == [text[:50] for text in wanted]
