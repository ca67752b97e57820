"""MAVLink FTP as PX4 main's MavlinkFTP answers it: raw FILE_TRANSFER_PROTOCOL over UDP with
pymavlink, the real MAVSDK ftp plugin, and the parameter file decoded by MAVProxy's own decoder."""

from __future__ import annotations

import asyncio
import struct
import time
from pathlib import Path

import pytest
from mavsdk.asyncio.plugins.ftp import FilesystemEntry, FtpAsync, FtpError, FtpResult
from pymavlink import mavutil

from sitl_stub import Fleet, grid_specs
from sitl_stub.services import component_metadata
from sitl_stub.vehicle.param_table import PX4_PARAMS, ParamType
from tests.stub.mavsdk_helpers import bounded, ground_station

ACK, NAK = 128, 129
OPEN_RO, READ, CREATE, WRITE, TERMINATE, RESET, LIST, BURST, REMOVE = 4, 5, 6, 7, 1, 2, 3, 15, 8
FILE_NOT_FOUND, FAIL_ERRNO, INVALID_SESSION, EOF, UNKNOWN, PROTECTED = 10, 2, 4, 6, 7, 9
EINVAL = 22


def decode_params(data: bytes) -> dict[str, tuple[float, float]]:
    """name -> (value, default), with MAVProxy's decoder (an independent reading of the format)."""
    param_ftp = pytest.importorskip("MAVProxy.modules.lib.param_ftp")
    pdata = param_ftp.ftp_param_decode(data)
    assert pdata is not None and pdata.defaults is not None
    defaults = {name.decode(): v for name, v, _t in pdata.defaults}
    return {name.decode(): (v, defaults[name.decode()]) for name, v, _t in pdata.params}


class FtpClient:
    def __init__(self, port: int, compid: int = 190) -> None:
        self.conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255,
                                               source_component=compid, dialect="common")
        self.seq = 0

    def request(self, opcode: int, data: bytes = b"", session: int = 0, offset: int = 0, size: int | None = None,
                seq: int | None = None) -> list[tuple[tuple[int, ...], bytes]]:
        """Send one request; every reply until the answer (a burst: until its last packet)."""
        seq = self.seq if seq is None else seq
        self.seq = seq + 1
        head = struct.pack("<HBBBBBBI", seq, session, opcode, len(data) if size is None else size, 0, 0, 0, offset)
        self.conn.mav.file_transfer_protocol_send(0, 1, 1, list((head + data).ljust(251, b"\0")))
        replies = []
        end_s = time.monotonic() + 2.0
        while time.monotonic() < end_s:
            m = self.conn.recv_match(type="FILE_TRANSFER_PROTOCOL", blocking=True, timeout=0.2)
            if m is None:
                continue
            raw = bytes(m.payload)
            header = struct.unpack("<HBBBBBBI", raw[:12])
            replies.append((header, raw[12 : 12 + header[3]]))
            if opcode != BURST or header[2] == NAK or header[5]:  # [5]: burst_complete
                return replies
        raise AssertionError(f"no reply to opcode {opcode}")

    def one(self, *args: object, **kwargs: object) -> tuple[tuple[int, ...], bytes]:
        (reply,) = self.request(*args, **kwargs)  # type: ignore[arg-type]
        return reply


def _raw_session(port: int) -> dict[str, object]:
    ftp = FtpClient(port)
    seen: dict[str, object] = {}
    try:
        ftp.conn.wait_heartbeat(timeout=3)
        ftp.conn.mav.command_long_send(1, 1, 520, 0, 1, 0, 0, 0, 0, 0, 0)  # REQUEST_AUTOPILOT_CAPABILITIES
        seen["capabilities"] = ftp.conn.recv_match(type="AUTOPILOT_VERSION", blocking=True, timeout=3).capabilities
        seen["missing"] = ftp.one(OPEN_RO, b"/fs/microsd/nothing.txt", session=55)
        seen["list_root"] = ftp.one(LIST, b"/")
        seen["list_log"] = ftp.one(LIST, b"@MAV_LOG")
        seen["list_missing"] = ftp.one(LIST, b"/no/such/dir")
        seen["traversal"] = ftp.one(LIST, b"/log/../..")
        seen["terminate_none"] = ftp.one(TERMINATE, session=3)
        seen["unknown"] = ftp.one(99)
        seen["remove"] = ftp.one(REMOVE, b"/log/x")
        seen["bad_query"] = ftp.one(OPEN_RO, b"@PARAM/param.pck?withdefaults=2")
        opened = ftp.one(OPEN_RO, b"@PARAM/param.pck?withdefaults=1", session=55)
        seen["open_again"] = ftp.one(OPEN_RO, b"@PARAM/param.pck?withdefaults=1", session=55, seq=ftp.seq - 1)
        seen["opened"] = opened
        session = opened[0][1]
        burst = ftp.request(BURST, session=session, size=200)
        seen["burst"] = burst
        seen["file"] = b"".join(data for header, data in burst if header[2] == ACK)
        seen["read"] = ftp.one(READ, session=session, offset=6, size=20)
        seen["read_eof"] = ftp.one(READ, session=session, offset=len(seen["file"]), size=20)  # type: ignore[arg-type]
        seen["reopened"] = ftp.one(OPEN_RO, b"@PARAM/param.pck")  # closes the open one: no NoSessions
        seen["reset"] = ftp.one(RESET)
        seen["read_after_reset"] = ftp.one(READ, session=0, size=20)
        ftp.one(OPEN_RO, b"@PARAM/param.pck")
        seen["read_wrong_session"] = ftp.one(READ, session=1, size=20)
        ftp.one(OPEN_RO, b"/nothing")  # a failed open still closes the session first
        seen["read_after_failed_open"] = ftp.one(READ, session=0, size=20)
        # Upload one parameter (MPC_XY_CRUISE = 7.5) as a packed file.
        entry = bytes([4, (len("MPC_XY_CRUISE") - 1) << 4]) + b"MPC_XY_CRUISE" + struct.pack("<f", 7.5)
        upload = struct.pack("<HHH", 0x671B, 1, 6 + len(entry)) + entry
        created = ftp.one(CREATE, b"@PARAM/param.pck")
        seen["write"] = ftp.one(WRITE, upload, session=created[0][1])
        seen["terminate_upload"] = ftp.one(TERMINATE, session=created[0][1])
        bad = ftp.one(CREATE, b"@PARAM/param.pck")
        ftp.one(WRITE, upload[:-1], session=bad[0][1])
        seen["terminate_bad_upload"] = ftp.one(TERMINATE, session=bad[0][1])
    finally:
        ftp.conn.close()
    return seen


async def test_px4_ftp_answers_over_pymavlink(udp_ports) -> None:  # type: ignore[no-untyped-def]
    (port,) = udp_ports(1)
    async with Fleet(grid_specs(1, ports=[port]), speed_factor=1.0) as fleet:
        s = await asyncio.wait_for(asyncio.to_thread(_raw_session, port), 60)
        cruise = fleet.vehicle(1).params["MPC_XY_CRUISE"]

    assert s["capabilities"] & mavutil.mavlink.MAV_PROTOCOL_CAPABILITY_FTP  # type: ignore[operator]

    def nak(name: str) -> bytes:
        header, data = s[name]  # type: ignore[misc]
        assert header[2] == NAK, name
        return data  # type: ignore[no-any-return]

    # A missing file: ENOENT goes out as FileNotFound; the NAK keeps the request's session and
    # answers seq + 1 with req_opcode set.
    (seq, session, _op, size, req_opcode, _bc, _pad, _ofs), data = s["missing"]  # type: ignore[misc]
    assert (seq, session, size, req_opcode, data) == (1, 55, 1, OPEN_RO, bytes([FILE_NOT_FOUND]))
    header, data = s["list_root"]  # type: ignore[misc]
    assert header[2] == ACK and data == b"Detc\0Dlog\0"
    assert nak("list_log") == bytes([EOF])  # the empty log directory (@MAV_LOG)
    assert nak("list_missing") == bytes([FILE_NOT_FOUND])
    assert nak("traversal") == bytes([PROTECTED])
    assert nak("terminate_none") == bytes([INVALID_SESSION])
    assert nak("unknown") == bytes([UNKNOWN])
    assert nak("remove") == bytes([PROTECTED])
    assert nak("bad_query") == bytes([FAIL_ERRNO, EINVAL])
    assert s["reopened"][0][2] == ACK  # type: ignore[index]
    assert nak("read_after_reset") == bytes([INVALID_SESSION])  # ResetSessions closed it
    assert nak("read_wrong_session") == bytes([INVALID_SESSION])  # PX4's one session is 0
    assert nak("read_after_failed_open") == bytes([INVALID_SESSION])
    assert nak("read_eof") == bytes([EOF])

    # The parameter file: its size in the open ACK (session 0 whatever the request said), a burst
    # of 239-byte packets (PX4 ignores the size asked for) ending in a NAK EOF marked
    # burst_complete, a retransmitted open answered with the same reply.
    header, data = s["opened"]  # type: ignore[misc]
    assert header[2] == ACK and header[1] == 0
    assert s["open_again"] == s["opened"]
    file = s["file"]
    assert isinstance(file, bytes) and struct.unpack("<I", data)[0] == len(file)
    burst = s["burst"]
    assert isinstance(burst, list)
    assert all(h[2] == ACK and h[3] == 239 for h, _d in burst[:-2]) and burst[-2][0][3] <= 239
    assert burst[-1][0][2] == NAK and burst[-1][1] == bytes([EOF]) and burst[-1][0][5] == 1  # burst_complete
    assert s["read"][1] == file[6:26]  # type: ignore[index]
    params = decode_params(file)
    assert list(params) == [p.name for p in PX4_PARAMS]
    for p in PX4_PARAMS:
        value, default = params[p.name]
        assert default == pytest.approx(p.default, rel=1e-6), p.name
        assert isinstance(value, int) == (p.type == ParamType.INT32), p.name

    # Upload: applied when the session terminates; a truncated file is refused (EINVAL).
    assert s["write"][0][2] == ACK and s["terminate_upload"][0][2] == ACK  # type: ignore[index]
    assert cruise == 7.5
    assert nak("terminate_bad_upload") == bytes([FAIL_ERRNO, EINVAL])


async def test_mavsdk_ftp_plugin_lists_and_downloads_the_parameter_file(udp_ports, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    (port,) = udp_ports(1)
    async with Fleet(grid_specs(1, ports=[port]), speed_factor=1.0) as fleet:
        async with ground_station([port]) as (_, drones):
            ftp = FtpAsync(drones[1].system)
            listing = await bounded(ftp.list_directory("/"))
            dirs = [(e.name, e.entry_type) for e in listing.entries]
            assert dirs == [("etc", FilesystemEntry.EntryType.DIRECTORY), ("log", FilesystemEntry.EntryType.DIRECTORY)]
            extras = await bounded(ftp.list_directory("/etc/extras"))
            size = len(component_metadata.GENERAL_XZ)
            assert [(e.name, e.entry_type, e.size_bytes) for e in extras.entries] == [
                ("component_general.json.xz", FilesystemEntry.EntryType.FILE, size)]
            for use_burst in (True, False):
                async for _progress in ftp.download("@PARAM/param.pck?withdefaults=1", str(tmp_path), use_burst):
                    pass
                params = decode_params((tmp_path / "param.pck?withdefaults=1").read_bytes())
                assert params["MAV_SYS_ID"] == (1, 1) and params["SYS_AUTOSTART"][0] == 4001
            fleet.vehicle(1).params.set("MPC_XY_CRUISE", 6.0)
            async for _progress in ftp.download("@PARAM/param.pck?withdefaults=1", str(tmp_path), True):
                pass
            assert decode_params((tmp_path / "param.pck?withdefaults=1").read_bytes())["MPC_XY_CRUISE"] == (6.0, 5.0)
            with pytest.raises(FtpError) as missing:
                async for _progress in ftp.download("/fs/microsd/nothing.txt", str(tmp_path), True):
                    pass
            assert missing.value.result == FtpResult.FILE_DOES_NOT_EXIST
