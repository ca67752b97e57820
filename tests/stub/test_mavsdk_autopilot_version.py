"""AUTOPILOT_VERSION as a PX4 SITL build of a release reports it, read through MAVSDK's info plugin."""

from __future__ import annotations

import platform

from mavsdk.asyncio.plugins.info import InfoAsync
from pymavlink.dialects.v20 import common as mavlink

from sitl_stub.pytest_plugin import StubFactory
from sitl_stub.services import px4_version
from sitl_stub.wire.messages import AutopilotVersion, Command
from sitl_stub.wire.modes import Cmd
from tests.stub.harness import Harness
from tests.stub.mavsdk_helpers import bounded, ground_station

# PX4's send_autopilot_capabilities(): these bits and no others
PX4_CAPABILITIES = (1 | 2 | 4 | 8 | 32 | 64 | 128 | 1024 | 8192 | 16384 | 32768)


def test_version_numbers_pack_as_px4_version_c_does() -> None:
    # `ver all` outputs in PX4 pull requests 18623 / 11676: "Release 10.0.0 (167772415)", "7.28.0 (119275775)"
    assert px4_version.version_number("10.0.0") == 167772415
    assert px4_version.version_number("7.28.0") == 119275775
    assert px4_version.version_number("v1.15.0") == 0x010F00FF
    assert px4_version.version_number("v1.15.0-12-g30e763b") & 0xFF == 0  # commits after the tag: dev
    assert px4_version.os_version("Darwin", "23.1.0") == 0
    assert px4_version.os_version("Linux", "6.8.0-49-generic") == 0x060800FF
    # first 5 bytes of the hash, little-endian, under 3 bytes of vendor version (0)
    assert px4_version.custom_version("30e763b6780061d70a14894e3e8b06e6a656f9b8") == bytes(
        [0, 0, 0, 0x78, 0xB6, 0x63, 0xE7, 0x30])


def test_autopilot_version_fields_on_the_wire() -> None:
    h = Harness()
    sends = h.deliver(Command(1, 1, int(Cmd.REQUEST_MESSAGE), 148, *[0.0] * 6))
    (version,) = [s.msg for s in sends if isinstance(s.msg, AutopilotVersion)]
    (decoded,) = mavlink.MAVLink(None).parse_buffer(h.vehicle.codec.encode(version))
    assert decoded.capabilities == PX4_CAPABILITIES
    assert decoded.flight_sw_version == decoded.middleware_sw_version == 0x010F00FF
    assert bytes(decoded.flight_custom_version) == bytes(decoded.middleware_custom_version) != bytes(8)
    assert bytes(decoded.os_custom_version) == bytes(8) and decoded.board_version == 1


async def test_mavsdk_info_reads_px4_release_version(px4_stub: StubFactory) -> None:
    stub = px4_stub()
    async with ground_station(stub.ports) as (_, drones):
        version = await bounded(InfoAsync(drones[1].system).get_version())
    assert (version.flight_sw_major, version.flight_sw_minor, version.flight_sw_patch) == (1, 15, 0)
    assert (version.flight_sw_vendor_major, version.flight_sw_vendor_minor) == (0, 0)
    # MAVSDK prints the 8 bytes last first, "30e763b678000000"; mavsdk 4.1's binding hands over 9 digits
    assert len(version.flight_sw_git_hash) >= 9 and "30e763b678000000".startswith(version.flight_sw_git_hash)
    assert version.flight_sw_version_type.name == "RELEASE"
    if platform.system() == "Linux":
        kernel = [int(n) for n in platform.release().split("-")[0].split(".")[:3]]
        assert [version.os_sw_major, version.os_sw_minor, version.os_sw_patch] == kernel
