"""Checks of single mission fields that read more than the field: a key file, a link URL."""

from __future__ import annotations

from urllib.parse import urlsplit

__all__ = ["read_signing_key", "signing_key_problem", "url_port"]


def read_signing_key(path: str) -> bytes:
    """The 32-byte key in a key file (64 hex digits, surrounding white space ignored)."""
    with open(path, encoding="ascii") as f:
        text = f.read(200)
    key = bytes.fromhex(text.strip())
    if len(key) != 32:
        raise ValueError(f"{len(key)} bytes")
    return key


def signing_key_problem(path: str) -> str | None:
    try:
        read_signing_key(path)
    except OSError as exc:
        return f"cannot read {path}: {exc.strerror} (a readable file with the key as 64 hex digits)"
    except (ValueError, UnicodeDecodeError) as exc:
        return f"{path} holds no 32-byte key ({exc}; write the key as 64 hex digits)"
    return None


def url_port(url: str) -> tuple[int | None, str | None]:
    """(port, None) of a network URL, (None, None) for serial, (None, problem) when the flight
    could not open it: the link and the port census read it with urlsplit, which raises."""
    if url.startswith("serial://"):
        return None, None
    try:
        parts = urlsplit(url)
        port = parts.port
    except ValueError:
        text = url.rpartition(":")[2]
        return None, f"{url!r} has no valid port {text!r} (scheme://host:port, port 1..65535)"
    if port is None or not 1 <= port <= 65535:
        return None, f"{url!r} has no port (scheme://host:port, port 1..65535)"
    return port, None

