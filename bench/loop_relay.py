"""The event loop's cost per datagram a guard relays, asyncio's loop against uvloop's, in one run.

Each of `--relays` relays is what a guard is on its data path (control/mavlink/guard.py): a UDP
endpoint that receives a datagram and sends it on with `transport.sendto`. A sender writes one
GLOBAL_POSITION_INT-sized datagram (40 bytes) to every relay, and a sink counts them out; the
next burst goes once the last one is in, so nothing queues or drops. The process's CPU time
(sender and sink included, the same for both loops) is divided by the datagrams relayed.
Repeats alternate the two loops, so a shared machine's speed, which moves within minutes,
falls on both alike; prints each loop's median and the ratio.

    python3 bench/loop_relay.py [--relays 250] [--datagrams 50000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import asyncio
import socket
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from swarmctl.control.mavlink.runner import loop_factory  # noqa: E402

Address = tuple[str, int]


class _Sink(asyncio.DatagramProtocol):
    def __init__(self) -> None:
        self.got = 0
        self.waiter: asyncio.Future[None] | None = None
        self.want = 0

    def datagram_received(self, data: bytes, addr: Address) -> None:
        self.got += 1
        if self.waiter is not None and self.got >= self.want and not self.waiter.done():
            self.waiter.set_result(None)


class _Relay(asyncio.DatagramProtocol):
    def __init__(self, out: list[asyncio.DatagramTransport], to: Address) -> None:
        self.out, self.to = out, to

    def datagram_received(self, data: bytes, addr: Address) -> None:
        self.out[0].sendto(data, self.to)


async def _relay_cpu_us(relays: int, datagrams: int) -> float:
    loop = asyncio.get_running_loop()
    sink_t, sink = await loop.create_datagram_endpoint(_Sink, local_addr=("127.0.0.1", 0))
    to = sink_t.get_extra_info("sockname")
    ends: list[tuple[asyncio.DatagramTransport, Address]] = []
    for _ in range(relays):
        out: list[asyncio.DatagramTransport] = []
        t, _ = await loop.create_datagram_endpoint(lambda out=out: _Relay(out, to), local_addr=("127.0.0.1", 0))
        out.append(t)
        ends.append((t, t.get_extra_info("sockname")))
    sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    payload = bytes(40)
    bursts = max(1, datagrams // relays)
    cpu0 = time.process_time()
    for _ in range(bursts):
        sink.want = sink.got + relays
        sink.waiter = loop.create_future()
        for _, addr in ends:
            sender.sendto(payload, addr)
        await asyncio.wait_for(sink.waiter, 10.0)
    cpu_s = time.process_time() - cpu0
    sender.close()
    for t, _ in ends:
        t.close()
    sink_t.close()
    return 1e6 * cpu_s / (bursts * relays)


def _once(factory: Callable[[], asyncio.AbstractEventLoop], relays: int, datagrams: int) -> float:
    with asyncio.Runner(loop_factory=factory) as runner:
        return runner.run(_relay_cpu_us(relays, datagrams))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--relays", type=int, default=250)
    p.add_argument("--datagrams", type=int, default=50_000)
    p.add_argument("--repeats", type=int, default=5)
    args = p.parse_args()
    # the very loops run_flight makes (control/mavlink/runner.py)
    loops = {name: loop_factory(name) for name in ("asyncio", "uvloop")}
    seen: dict[str, list[float]] = {name: [] for name in loops}
    for _ in range(args.repeats):
        for name, factory in loops.items():
            seen[name].append(_once(factory, args.relays, args.datagrams))
    med = {name: statistics.median(v) for name, v in seen.items()}
    for name, v in seen.items():
        print(f"{name:8s} CPU us per relayed datagram: median {med[name]:.1f}  ({', '.join(f'{x:.1f}' for x in v)})")
    print(f"uvloop / asyncio: {med['uvloop'] / med['asyncio']:.2f}")


if __name__ == "__main__":
    main()
