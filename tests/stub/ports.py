"""A run of consecutive free UDP ports, for the CLI's --base-port (vehicle i uses base+i)."""

from __future__ import annotations

from collections.abc import Callable


def consecutive_free_ports(free_ports: Callable[..., list[int]], count: int) -> int:
    """The base of `count` consecutive ports from `free_ports` (the conftest helper), every one
    of them leased: a neighbour that was only free a moment ago can be leased by another test
    (an xdist worker) and then two tests share it."""
    return free_ports(count, consecutive=True)[0]
