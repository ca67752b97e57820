"""UDP ports for ground stations to listen on, leased so that parallel runs never share one.

With `udpin` the client listens and the vehicle sends first, so the vehicle must know the port
before anyone listens there: the port is picked now and bound later by someone else. Three ways
that goes wrong, and what this module does about each:

- A second bind of a UDP port can succeed (MAVSDK and pymavlink set SO_REUSEADDR) and then the
  two listeners share, or steal, each other's traffic. Before a port is leased it is bound once
  without SO_REUSEADDR: that fails if anybody listens there, with or without the option.
- Between that check and the client's bind, any socket bound to port 0 (this stub's own vehicle
  sockets, other tests, other programs) may be handed the same number by the kernel. Ports are
  therefore picked below the kernel's ephemeral range, which port 0 never hands out.
- Two processes (pytest-xdist workers, two developers' runs) may pick the same number at the same
  moment. A lease holds a bound TCP socket on each port for as long as it lasts (TCP and UDP
  numbers are separate spaces, so this costs the client nothing): only one lease in the machine
  can hold a port, and the kernel frees it when the process dies, however it dies.
"""

from __future__ import annotations

import random
import socket
from dataclasses import dataclass, field
from pathlib import Path

# Linux's default; macOS and Windows start theirs at 49152, above it.
_EPHEMERAL_FALLBACK = (32768, 60999)
_LOWEST_PORT = 20000  # clear of the well-known MAVLink ports (14540.., 14550, 18570..)
_MIN_POOL = 1000
_TRIES_PER_PORT = 200


def ephemeral_range(path: Path = Path("/proc/sys/net/ipv4/ip_local_port_range")) -> tuple[int, int]:
    """The ports the kernel hands out for port 0 (inclusive)."""
    try:
        low, high = (int(x) for x in path.read_text().split())
    except (OSError, ValueError):
        return _EPHEMERAL_FALLBACK
    return low, high


def lease_pool(ephemeral: tuple[int, int] | None = None) -> range:
    """The ports a lease picks from: below the ephemeral range, or above it if that is larger.
    A machine whose ephemeral range leaves neither (under 1000 ports) gets every unprivileged
    port, and the check-before-lease alone (not race-free against port 0 binds)."""
    low, high = ephemeral if ephemeral is not None else ephemeral_range()
    below = range(_LOWEST_PORT, max(_LOWEST_PORT, low))
    above = range(max(high + 1, _LOWEST_PORT), 65536)
    best = max(below, above, key=len)
    return best if len(best) >= _MIN_POOL else range(1024, 65536)


@dataclass
class PortLease:
    """UDP ports nobody listened on when leased and no other lease can take until released."""

    ports: list[int]
    _tokens: list[socket.socket] = field(default_factory=list, repr=False)

    def release(self) -> None:
        for token in self._tokens:
            token.close()
        self._tokens.clear()

    def __enter__(self) -> PortLease:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def lease_udp_ports(count: int, *, pool: range | None = None, rng: random.Random | None = None) -> PortLease:
    """Lease `count` distinct UDP ports for clients to bind (`udpin://0.0.0.0:PORT`)."""
    if count < 0:
        raise ValueError(f"count must be >= 0, got {count}")
    pool = lease_pool() if pool is None else pool
    rng = random.Random() if rng is None else rng  # seeded from the OS: workers pick differently
    lease = PortLease([])
    try:
        for _ in range(count):
            port, token = _lease_one(pool, rng)
            lease.ports.append(port)
            lease._tokens.append(token)
    except BaseException:
        lease.release()
        raise
    return lease


def lease_consecutive_udp_ports(count: int, *, pool: range | None = None, rng: random.Random | None = None,
                                tries: int = _TRIES_PER_PORT) -> PortLease:
    """Lease a run of `count` consecutive UDP ports (a CLI's `--base-port`: vehicle i on base+i),
    every one of them held as `lease_udp_ports` holds one."""
    if count < 1:
        raise ValueError(f"count must be >= 1, got {count}")
    pool = lease_pool() if pool is None else pool
    rng = random.Random() if rng is None else rng
    for _ in range(tries if len(pool) >= count else 0):
        base = rng.randrange(pool.start, pool.stop - count + 1)
        lease = PortLease([])
        for port in range(base, base + count):
            token = _token(socket.SOCK_STREAM, port)
            if token is None or not _free(socket.SOCK_DGRAM, port):
                if token is not None:
                    token.close()
                break
            lease.ports.append(port)
            lease._tokens.append(token)
        if len(lease.ports) == count:
            return lease
        lease.release()
    raise RuntimeError(f"no run of {count} free UDP ports in {pool.start}..{pool.stop - 1} after {tries} tries")


def lease_tcp_ports(count: int, *, pool: range | None = None, rng: random.Random | None = None) -> PortLease:
    """Lease `count` distinct TCP ports for servers to bind (a WebSocket server's port): the mirror
    image of `lease_udp_ports`, the token a bound UDP socket on the number, the port checked free
    for TCP. A UDP lease never takes one (its UDP check fails on the token), nor one of its ports."""
    if count < 0:
        raise ValueError(f"count must be >= 0, got {count}")
    pool = lease_pool() if pool is None else pool
    rng = random.Random() if rng is None else rng
    lease = PortLease([])
    try:
        while len(lease.ports) < count:
            for _ in range(_TRIES_PER_PORT):
                port = rng.choice(pool)
                token = _token(socket.SOCK_DGRAM, port)
                if token is None:
                    continue
                if port not in lease.ports and _free(socket.SOCK_STREAM, port):
                    lease.ports.append(port)
                    lease._tokens.append(token)
                    break
                token.close()
            else:
                raise RuntimeError(f"no free TCP port found in {pool.start}..{pool.stop - 1}")
    except BaseException:
        lease.release()
        raise
    return lease


def _lease_one(pool: range, rng: random.Random) -> tuple[int, socket.socket]:
    for _ in range(_TRIES_PER_PORT):
        port = rng.choice(pool)
        token = _token(socket.SOCK_STREAM, port)
        if token is None:
            continue  # another lease holds it (or a TCP server: skip it anyway)
        if _free(socket.SOCK_DGRAM, port):
            return port, token
        token.close()
    raise RuntimeError(f"no free UDP port found in {pool.start}..{pool.stop - 1} after {_TRIES_PER_PORT} tries")


def _token(kind: int, port: int) -> socket.socket | None:
    """A socket of `kind` bound to the port on loopback, held as the lease's token; None if taken."""
    sock = socket.socket(socket.AF_INET, kind)
    try:
        sock.bind(("127.0.0.1", port))
    except OSError:
        sock.close()
        return None
    return sock


def _free(kind: int, port: int) -> bool:
    # 0.0.0.0 without SO_REUSEADDR conflicts with any listener on the port, on any address.
    with socket.socket(socket.AF_INET, kind) as sock:
        try:
            sock.bind(("0.0.0.0", port))
        except OSError:
            return False
    return True
