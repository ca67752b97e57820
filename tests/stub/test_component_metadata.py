"""COMPONENT_METADATA / COMPONENT_INFORMATION as PX4 answers them, and the general metadata file
they point to, downloaded by MAVSDK's component_metadata plugin over MAVLink FTP."""

from __future__ import annotations

import asyncio
import json
import lzma
import struct
import zlib
from pathlib import Path

import pytest
from mavsdk.asyncio.plugins.component_metadata import ComponentMetadataAsync, ComponentMetadataError, MetadataType
from pymavlink.generator.mavcrc import x25crc

from sitl_stub.pytest_plugin import StubFactory
from sitl_stub.services import component_metadata
from sitl_stub.services.ftp import Header
from sitl_stub.wire.messages import Command, CommandAck
from sitl_stub.wire.modes import Cmd
from sitl_stub.wire.stream_messages import ComponentInformation, ComponentMetadata
from tests.stub.harness import Harness
from tests.stub.mavsdk_helpers import bounded, ground_station


def test_crc_is_mavlinks_crc32_of_the_uncompressed_json() -> None:
    data = component_metadata.GENERAL_JSON
    # start 0, no final xor: zlib's CRC-32 started from all ones and inverted back
    assert component_metadata.mavlink_crc32(data) == zlib.crc32(data, 0xFFFFFFFF) ^ 0xFFFFFFFF
    assert lzma.decompress(component_metadata.GENERAL_XZ) == data
    assert json.loads(data) == {"version": 1, "metadataTypes": []}


@pytest.mark.parametrize(
    ("msg_id", "kind", "crc_extra"), [(397, ComponentMetadata, 182), (395, ComponentInformation, 0)]
)
def test_request_message_answers_with_the_uri(msg_id: int, kind: type, crc_extra: int) -> None:
    h = Harness()
    sends = h.deliver(Command(1, 1, int(Cmd.REQUEST_MESSAGE), float(msg_id), *[0.0] * 6))
    assert [s.msg.result for s in sends if isinstance(s.msg, CommandAck)] == [0]
    (reply,) = [s.msg for s in sends if isinstance(s.msg, kind)]
    frame = h.vehicle.codec.encode(reply)
    assert frame[0] == 0xFD and int.from_bytes(frame[7:10], "little") == msg_id
    crc = x25crc(frame[1:-2])
    crc.accumulate([crc_extra])
    assert struct.unpack("<H", frame[-2:])[0] == crc.crc  # framed with the definition's CRC_EXTRA
    assert component_metadata.GENERAL_URI.encode() in frame


async def test_mavsdk_downloads_the_general_metadata_over_ftp(
    px4_stub: StubFactory, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # MAVSDK caches the files by CRC under $HOME/.cache: start from an empty one
    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / ".cache"))
    stub = px4_stub()
    opened: list[str] = []

    def watch_ftp(fleet: object) -> None:
        ftp = fleet.vehicle(1).ftp  # type: ignore[attr-defined]
        serve = ftp.on_request

        def record(src: tuple[int, int], msg: object, wall_s: float) -> object:
            header = Header.parse(bytes(msg.payload))  # type: ignore[attr-defined]
            if header.opcode == 4:  # OpenFileRO
                opened.append(header.text())
            return serve(src, msg, wall_s)

        ftp.on_request = record

    stub.call(watch_ftp)
    async with ground_station(stub.ports) as (_, drones):
        plugin = ComponentMetadataAsync(drones[1].system)
        updates = plugin.subscribe_metadata_available()
        first = asyncio.ensure_future(anext(updates))
        await asyncio.sleep(0.2)
        await bounded(plugin.request_autopilot_component())
        update = await asyncio.wait_for(first, 10.0)
        assert update.type == MetadataType.ALL_COMPLETED
        with pytest.raises(ComponentMetadataError, match="NOT_AVAILABLE"):
            await bounded(plugin.get_metadata(1, MetadataType.PARAMETER))  # the general file lists none
    assert opened == ["etc/extras/component_general.json.xz"]
    (cached,) = tmp_path.rglob(f"*crc-{component_metadata.GENERAL_CRC:08x}_type-00*.cache")
    assert cached.read_bytes() == component_metadata.GENERAL_JSON
