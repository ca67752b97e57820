"""What AUTOPILOT_VERSION says: the numbers a PX4 SITL build of a release tag reports.

PX4 main's `Mavlink::send_autopilot_capabilities()` (src/modules/mavlink/mavlink_main.cpp) fills
the message from src/lib/version/version.c:

- flight_sw_version and middleware_sw_version both `px4_firmware_version()`: the git tag as
  major << 24 | minor << 16 | patch << 8 | type, type 255 for a release tag (`version_tag_to_number`).
- flight_custom_version: the build's git hash as a uint64 of its first 16 hex digits, masked to the
  first 5 bytes (`& 0xFFFFFFFFFF000000`), copied little-endian, then its first 3 bytes overwritten
  by `px4_firmware_vendor_version() >> 8` (0 for a plain release tag); middleware_custom_version the
  masked hash alone; os_custom_version `px4_os_version_binary()`, always 0.
- os_sw_version: on Linux the kernel release of the host (`uname`, cut at the first '-') through
  the same `version_tag_to_number`; 0 on macOS (version.c has no Darwin version).
- board_version `px4_board_version()`, 1 outside NuttX; vendor_id / product_id 0 (no CDC ACM).

The release the stub claims to be is v1.15.0, whose tag points at commit 30e763b6780061d7...
"""

from __future__ import annotations

import platform
import re

RELEASE_TAG = "v1.15.0"
RELEASE_GIT_HASH = "30e763b6780061d70a14894e3e8b06e6a656f9b8"
_TYPE_RELEASE = 255
_TYPE_DEV = 0
BOARD_VERSION = 1


def version_number(tag: str) -> int:
    """A release-style tag (`v1.15.0`, a kernel `6.8.0`) as PX4 packs it; 0 if it has not 3 numbers.
    Only PX4's release and dev cases: a tag with commits after it (`v1.15.0-12-gabc`) is dev."""
    numbers = [int(n) for n in re.findall(r"\d+", tag)]
    if len(numbers) < 3:
        return 0
    dev = tag.count("-") == 1 or tag.count("-") == 2
    major, minor, patch = (n & 0xFF for n in numbers[:3])
    return major << 24 | minor << 16 | patch << 8 | (_TYPE_DEV if dev else _TYPE_RELEASE)


def custom_version(git_hash: str) -> bytes:
    """flight_custom_version / middleware_custom_version for a release tag (vendor version 0)."""
    masked = int(git_hash[:16], 16) & 0xFFFFFFFFFF000000
    return masked.to_bytes(8, "little")


def os_version(system: str | None = None, release: str | None = None) -> int:
    system = platform.system() if system is None else system
    if system != "Linux":
        return 0
    kernel = (platform.release() if release is None else release).split("-", 1)[0]
    return version_number(kernel)


FLIGHT_SW_VERSION = version_number(RELEASE_TAG)
FLIGHT_CUSTOM_VERSION = custom_version(RELEASE_GIT_HASH)
OS_SW_VERSION = os_version()
