"""Who is on a known way back to readiness, and how soon, decided from one look at each UAV.

The round loop waits with nobody to fly as long as some UAV will be ready again
(`loop.IdleWatch`); this says which ones will be and estimates when. A UAV is on a known way
back when its link is good, it is not released, and it is doing one of the steps of a battery
trip through the base: flying home, landing, standing for a swap or a charge, climbing back (or,
missing in the air with its link back, about to hold and rejoin). A trip is known only where the
mission models the UAV's battery (`fleet.endurance_s`, and so the base's swap or charger): a low
battery on the ground without one may never come back up, and the run must not wait for it. The times are those of the
simulator's model (`core.energy`: PX4's speeds, the base's `Recharge`), so a flight and its
simulation wait alike.
"""

from __future__ import annotations

from dataclasses import dataclass

from ...core.energy import PX4_DEFAULTS, Recharge, must_leave
from ...core.roles import UavState
from .observations import Telemetry

__all__ = ["WayBack", "ready_in_s", "soonest_ready_s"]


@dataclass(frozen=True)
class WayBack:
    """One UAV as the round loop sees it while nobody can fly."""

    role: UavState
    tel: Telemetry
    link_ok: bool
    released: bool
    home_m: float | None  # horizontal distance to its home; None: no position
    layer_alt_m: float
    on_ground_for_s: float = 0.0  # how long it has stood disarmed (a swap's clock starts at the disarm)
    cooldown_s: float = 0.0  # mission seconds until it may rejoin after misbehaving
    serviced: bool = True  # the base swaps or charges its battery (the mission models it)


def ready_in_s(w: WayBack, *, speed_m_s: float, recharge: Recharge, leave_percent: float,
               rejoin_percent: float) -> float | None:
    """Seconds until the UAV is up at its layer over the base, ready to rejoin; None when it
    is on no known way back (lost, released, or somewhere the controller cannot foresee)."""
    if w.released or not w.link_ok:
        return None
    if w.role in (UavState.ACTIVE, UavState.BUSY):
        return 0.0
    af, pct = PX4_DEFAULTS, w.tel.battery_percent
    climb_s = af.takeoff_s(w.layer_alt_m)
    charged = pct is None or pct >= rejoin_percent
    if w.tel.in_air:
        if w.role is UavState.MISSING and not must_leave(pct, leave_percent):
            return w.cooldown_s  # its link is back: it holds and asks to rejoin
        if w.home_m is None or not w.serviced:
            return None
        home_s = af.move_s(w.home_m, speed_m_s) + af.landing_s(w.layer_alt_m)
        ground_s, _ = recharge.ground_s(100.0 if pct is None else pct, rejoin_percent)
        return max(home_s + ground_s + climb_s, w.cooldown_s)
    if charged:
        ground_s = 0.0  # a fresh battery is in (or it never ran low): it takes off
    elif not w.serviced:
        return None
    elif recharge.charge_s is not None:
        ground_s, _ = recharge.ground_s(0.0 if pct is None else pct, rejoin_percent)
    else:
        ground_s = max(recharge.swap_s - w.on_ground_for_s, 0.0)
    return max(ground_s + climb_s, w.cooldown_s)


def soonest_ready_s(ways: dict[str, WayBack], *, speed_m_s: float, recharge: Recharge, leave_percent: float,
                    rejoin_percent: float) -> tuple[str, float] | None:
    """The UAV that will be ready first and in how long; None: nobody is on a way back."""
    known = [(t, u) for u, w in ways.items()
             if (t := ready_in_s(w, speed_m_s=speed_m_s, recharge=recharge, leave_percent=leave_percent,
                                 rejoin_percent=rejoin_percent)) is not None]
    if not known:
        return None
    t, u = min(known)
    return u, t
