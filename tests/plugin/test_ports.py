"""Port leases: what keeps two parallel fleets (xdist workers, two runs) off one UDP port."""

from __future__ import annotations

import socket
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from sitl_stub.ports import ephemeral_range, lease_consecutive_udp_ports, lease_pool, lease_udp_ports
from tests.plugin.setup_plugin import REPO


def free_run(count: int) -> range:
    """`count` consecutive ports in the lease pool that nobody uses now."""
    pool = lease_pool()
    with lease_udp_ports(1) as probe:
        start = probe.ports[0]
    for base in [*range(start, pool.stop - count), *range(pool.start, start)]:
        if all(_udp_and_tcp_free(p) for p in range(base, base + count)):
            return range(base, base + count)
    raise RuntimeError("no free run of ports")


def _udp_and_tcp_free(port: int) -> bool:
    for kind in (socket.SOCK_DGRAM, socket.SOCK_STREAM):
        with socket.socket(socket.AF_INET, kind) as sock:
            try:
                sock.bind(("0.0.0.0", port))
            except OSError:
                return False
    return True


def test_the_pool_is_outside_the_ephemeral_range_that_port_0_binds_use() -> None:
    low, high = ephemeral_range()
    pool = lease_pool()
    assert len(pool) >= 1000
    assert pool.stop - 1 < low or pool.start > high
    assert lease_pool((32768, 60999)) == range(20000, 32768)
    assert lease_pool((10000, 60999)) == range(61000, 65536)
    assert lease_pool((1024, 65000)) == range(1024, 65536)  # no room either side: everything, checked


def test_the_kernel_hands_out_no_pool_port_for_a_port_0_bind() -> None:
    pool = lease_pool()
    socks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(50)]
    try:
        for sock in socks:
            sock.bind(("127.0.0.1", 0))
        assert not any(sock.getsockname()[1] in pool for sock in socks)
    finally:
        for sock in socks:
            sock.close()


def test_a_leased_port_is_not_leased_again_until_released() -> None:
    pool = free_run(3)
    first = lease_udp_ports(3, pool=pool)
    try:
        assert sorted(first.ports) == list(pool)
        with pytest.raises(RuntimeError, match="no free UDP port"):
            lease_udp_ports(1, pool=pool)
    finally:
        first.release()
    again = lease_udp_ports(3, pool=pool)
    assert sorted(again.ports) == list(pool)
    again.release()


def test_another_process_cannot_lease_a_port_this_one_holds(tmp_path: Path) -> None:
    pool = free_run(2)
    script = textwrap.dedent(
        f"""
        from sitl_stub.ports import lease_udp_ports
        try:
            lease_udp_ports(1, pool=range({pool.start}, {pool.stop}))
        except RuntimeError:
            print("refused")
        else:
            print("leased")
        """
    )
    with lease_udp_ports(2, pool=pool):
        held = subprocess.run([sys.executable, "-c", script], cwd=REPO, capture_output=True, text=True, timeout=60)
    free = subprocess.run([sys.executable, "-c", script], cwd=REPO, capture_output=True, text=True, timeout=60)
    assert held.stdout.strip() == "refused", held.stderr
    assert free.stdout.strip() == "leased", free.stderr


def test_a_port_someone_listens_on_is_never_leased_even_with_so_reuseaddr() -> None:
    pool = free_run(1)
    listener = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as MAVSDK and pymavlink bind
    listener.bind(("0.0.0.0", pool.start))
    try:
        with pytest.raises(RuntimeError, match="no free UDP port"):
            lease_udp_ports(1, pool=pool)
    finally:
        listener.close()


def test_a_client_can_bind_the_leased_port_while_the_lease_holds_it() -> None:
    with lease_udp_ports(2) as lease:
        assert len(set(lease.ports)) == 2
        for port in lease.ports:
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as client:
                client.bind(("0.0.0.0", port))


def test_a_consecutive_run_is_leased_whole() -> None:
    pool = free_run(6)
    run = lease_consecutive_udp_ports(3, pool=pool)
    try:
        assert run.ports == list(range(run.ports[0], run.ports[0] + 3))
        # every port of the run is held: what is left of the pool has no room for another run
        # that overlaps it, and a single lease never gets one of its ports
        single = lease_udp_ports(3, pool=pool)
        assert not set(single.ports) & set(run.ports)
        single.release()
    finally:
        run.release()
    with pytest.raises(RuntimeError, match="no run of 7"):
        lease_consecutive_udp_ports(7, pool=pool, tries=20)
