"""The component metadata PX4 points to: REQUEST_MESSAGE COMPONENT_METADATA (397) or the older
COMPONENT_INFORMATION (395) answered with the URI of the general metadata file, served over
MAVLink FTP.

PX4 main's streams/COMPONENT_METADATA.hpp and COMPONENT_INFORMATION.hpp both answer with
"mftp://etc/extras/component_general.json.xz" and `component_information::component_general_crc`,
MAVLink's CRC32 of the uncompressed JSON (src/lib/component_information/generate_crc.py: the
reflected 0xEDB88320 table, start 0, no final xor). The JSON is `{"version": 1, "metadataTypes":
[...]}` (generate_component_general.py), compressed with xz. PX4 lists its parameter, events and
actuator metadata files there; the stub has none of those files, so its list is empty: a client
learns that the component offers no further metadata, rather than waiting for files that never come.
"""

from __future__ import annotations

import json
import lzma

GENERAL_URI = "mftp://etc/extras/component_general.json.xz"
GENERAL_FTP_PATH = "/etc/extras/component_general.json.xz"


def _crc32_table() -> list[int]:
    table = []
    for byte in range(256):
        value = byte
        for _ in range(8):
            value = (value >> 1) ^ 0xEDB88320 if value & 1 else value >> 1
        table.append(value)
    return table


_TABLE = _crc32_table()


def mavlink_crc32(data: bytes, crc: int = 0) -> int:
    for byte in data:
        crc = (crc >> 8) ^ _TABLE[(crc ^ byte) & 0xFF]
    return crc


GENERAL_JSON = json.dumps({"version": 1, "metadataTypes": []}).encode()
GENERAL_CRC = mavlink_crc32(GENERAL_JSON)
GENERAL_XZ = lzma.compress(GENERAL_JSON, format=lzma.FORMAT_XZ, preset=9)
FILES: dict[str, bytes] = {GENERAL_FTP_PATH: GENERAL_XZ}  # path as the FTP server normalises it
