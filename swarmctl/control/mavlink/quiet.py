"""MAVSDK's asynchronous commands sent with no Python callback, for links whose guard answers them.

A Python callback given to MAVSDK is called from MAVSDK's own thread, which must take the GIL
from the event loop for each answer. Once the guard answered a goto from the ack it passed
(decide/acks.py), MAVSDK's answer still came that way, 250 times a round at 250 UAVs, while the
loop was sending the rest of the round and reading the guards (BENCHMARKS.md, "Gotos with no
Python callback"). MAVSDK's C API takes a null callback for these commands (cmavsdk's
`mavsdk_action_goto_location_async` and `mavsdk_action_set_current_speed_async` call the user's
callback only when it is set); MAVSDK-Python's plugin always wraps one. So for a guarded link the
command goes to the plugin's C function itself (`_lib`, the handle from `_require_handle()`)
with a null callback of the function's own type, and the guard's answer is the only one.

Those two names are the plugin's, not a public API: `quiet` returns None when either is
missing or the C function is not shaped as expected (another MAVSDK-Python), and the link then
sends through the plugin with a callback as before (answers.py).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

__all__ = ["quiet"]


def quiet(plugin: Any, c_name: str, n_args: int) -> Callable[..., None] | None:
    """`call(*args)` sending `c_name(handle, *args, NULL callback, NULL user data)` for the
    plugin's handle; None when the plugin does not offer it as MAVSDK-Python 4 does. `n_args`
    is the command's own arguments (between the handle and the callback)."""
    lib = getattr(plugin, "_lib", None)
    handle = getattr(plugin, "_require_handle", None)
    fn = getattr(lib, c_name, None) if lib is not None else None
    argtypes = getattr(fn, "argtypes", None)
    if fn is None or not callable(handle) or argtypes is None or len(argtypes) != n_args + 3:
        return None
    callback_type = argtypes[-2]
    if not hasattr(callback_type, "_restype_") or not hasattr(callback_type, "_argtypes_"):
        return None  # not a ctypes function pointer type
    null = callback_type()  # a function pointer of that type, null
    if null:
        return None

    def call(*args: Any) -> None:
        fn(handle(), *args, null, None)

    return call
