"""`--console [HOST:]PORT` and who may bind where: loopback needs no token file, anything else does."""

from __future__ import annotations

import ipaddress

__all__ = ["parse_console_address", "is_loopback"]


def parse_console_address(text: str) -> tuple[str, int]:
    """`PORT` or `HOST:PORT` -> (host, port); ValueError with one line when it is neither."""
    host, sep, port_text = text.rpartition(":")
    host = host if sep else "127.0.0.1"
    host = host[1:-1] if host.startswith("[") and host.endswith("]") else host
    try:
        port = int(port_text)
    except ValueError:
        raise ValueError(f"--console {text}: not [HOST:]PORT (e.g. 8080 or 127.0.0.1:8080)") from None
    if not 0 <= port <= 65535 or not host:  # 0: a free port the console prints (tests)
        raise ValueError(f"--console {text}: not [HOST:]PORT with a port 0-65535 (e.g. 8080 or 127.0.0.1:8080)")
    return host, port


def is_loopback(host: str) -> bool:
    """Only this machine can reach `host` (127.0.0.0/8, ::1, localhost)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False  # a name: it may resolve to anything
