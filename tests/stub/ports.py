"""A run of consecutive free UDP ports, for the CLI's --base-port (vehicle i uses base+i)."""

from __future__ import annotations

import socket
from collections.abc import Callable


def consecutive_free_ports(free_ports: Callable[[int], list[int]], count: int, tries: int = 50) -> int:
    """A base port from the kernel (via `free_ports`, the conftest helper) whose next count-1
    neighbours were free a moment ago too."""
    for _ in range(tries):
        base = free_ports(1)[0]
        if base + count > 65535:
            continue
        sockets = []
        try:
            for port in range(base, base + count):
                sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                sockets.append(sock)
                sock.bind(("0.0.0.0", port))
            return base
        except OSError:
            continue
        finally:
            for sock in sockets:
                sock.close()
    raise RuntimeError(f"no run of {count} free UDP ports after {tries} tries")
