"""python -m sitl_stub --count N [...]: run N PX4-like vehicles until Ctrl-C (exit code 0)."""

from __future__ import annotations

import argparse
import asyncio
import dataclasses
import json
import signal
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .control import ControlChannel
from .fleet import DEFAULT_HOME, Fleet, grid_specs
from .radio_link import RadioSettings
from .wire.signing import parse_hex_key


def _home(text: str) -> tuple[float, float, float]:
    try:
        lat, lon, alt = (float(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError("expected LAT,LON,ALT (degrees, degrees, metres AMSL)") from None
    return lat, lon, alt


def _lat_lon(text: str) -> tuple[float, float]:
    try:
        lat, lon = (float(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError("expected LAT,LON (degrees)") from None
    return lat, lon


def _param(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    if not sep:
        raise argparse.ArgumentTypeError("expected NAME=VALUE")
    return name.strip(), float(value)


def _signing_key(text: str) -> bytes:
    try:
        return parse_hex_key(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m sitl_stub", description=__doc__)
    parser.add_argument("--count", type=int, required=True, help="number of vehicles")
    parser.add_argument("--base-port", type=int, default=14540, help="vehicle i sends to UDP 127.0.0.1:BASE_PORT+i")
    parser.add_argument("--sysid-start", type=int, default=1, help="vehicle i has MAVLink sysid SYSID_START+i")
    parser.add_argument("--home", type=_home, default=DEFAULT_HOME, help="LAT,LON,ALT of vehicle 0 (AMSL metres)")
    parser.add_argument("--spacing-m", type=float, default=2.0,
                        help="vehicles stand this far apart, in a row to the east")
    parser.add_argument("--speed-factor", type=float, default=1.0,
                        help="physics and battery run this much faster than wall time")
    parser.add_argument("--battery-endurance-s", type=float, default=1200.0,
                        help="hover time on a full battery (simulated s)")
    service = parser.add_mutually_exclusive_group()
    service.add_argument("--battery-swap-s", type=float, default=None,
                         help="a vehicle disarmed at home gets a fresh battery after this long (simulated s)")
    service.add_argument("--battery-charge-s", type=float, default=None,
                         help="a vehicle disarmed at home charges from empty to full in this long (simulated s)")
    parser.add_argument("--gps-noise-m", type=float, default=0.0,
                        help="1-sigma GPS position noise in metres (0: exact)")
    parser.add_argument("--seed", type=int, default=0, help="seed for the GPS noise (and the radio's soft edge)")
    parser.add_argument("--param", type=_param, action="append", default=[],
                        help="PX4 parameter override NAME=VALUE (repeatable)")
    parser.add_argument("--stream-profile", choices=("onboard", "normal", "fleet"), default="onboard",
                        help="stream rates: onboard (the default: PX4 SITL's link to 14540, MAVSDK's), normal (PX4's "
                             "ground-station link, to 14550) or fleet (not PX4's: trimmed, a third of onboard's CPU)")
    parser.add_argument("--signing-key", type=_signing_key, default=None, metavar="HEX",
                        help="MAVLink 2 signing key, 64 hex digits (32 bytes), for every vehicle: frames are "
                             "signed, unsigned or wrongly signed ones dropped (as PX4 with a key)")
    radio = parser.add_argument_group("radio medium (off unless --radio-range-m is given)")
    radio.add_argument("--radio-range-m", type=float, default=None,
                       help="radios hear each other up to this far (3-D metres); vehicles relay for each other")
    radio.add_argument("--base-radio", type=_lat_lon, default=None, metavar="LAT,LON",
                       help="where the ground station's radio stands (default: over vehicle 0's home)")
    radio.add_argument("--base-antenna-m", type=float, default=0.0,
                       help="the ground station's antenna height above the ground")
    radio.add_argument("--radio-hop-latency-s", type=float, default=0.01,
                       help="each hop delays a datagram this long (wall s)")
    radio.add_argument("--radio-soft-edge", action="store_true",
                       help="seeded shadowing and a delivery chance that fades around the range, not a hard edge")
    parser.add_argument("--control-port", type=int, default=None, help="UDP port on 127.0.0.1 for JSON fault requests")
    parser.add_argument("--faults", type=Path, default=None,
                        help="YAML/JSON file: a list of faults, or {faults: [...]}")
    return parser


def load_faults(path: Path) -> list[dict[str, Any]]:
    text = path.read_text()
    if path.suffix.lower() == ".json":
        data: Any = json.loads(text)
    else:
        import yaml

        data = yaml.safe_load(text)
    if isinstance(data, dict):
        data = data.get("sitl", data).get("faults", [])
    if not isinstance(data, list):
        raise ValueError(f"{path}: expected a list of faults")
    return data


async def run(args: argparse.Namespace) -> int:
    specs = grid_specs(
        args.count, args.base_port, args.sysid_start, args.home, args.spacing_m, args.battery_endurance_s
    )
    specs = [dataclasses.replace(s, battery_swap_s=args.battery_swap_s, battery_charge_s=args.battery_charge_s)
             for s in specs]
    if args.param:
        overrides = dict(args.param)
        specs = [dataclasses.replace(s, params=overrides) for s in specs]
    specs = [dataclasses.replace(s, stream_profile=args.stream_profile) for s in specs]
    if args.signing_key is not None:
        specs = [dataclasses.replace(s, signing_key=args.signing_key) for s in specs]
    faults = load_faults(args.faults) if args.faults else []
    radio = None if args.radio_range_m is None else RadioSettings(
        args.radio_range_m, args.base_radio, args.base_antenna_m, args.radio_hop_latency_s,
        soft_edge=args.radio_soft_edge, seed=args.seed,
    )
    fleet = Fleet(specs, speed_factor=args.speed_factor, faults=faults, gps_noise_m=args.gps_noise_m, seed=args.seed,
                  radio=radio)
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, stop.set)
    await fleet.start()
    control = await ControlChannel.open(fleet, args.control_port) if args.control_port is not None else None
    last = specs[-1]
    print(
        f"sitl_stub: {len(specs)} vehicle(s), sysid {specs[0].sysid}..{last.sysid} -> udp 127.0.0.1:"
        f"{specs[0].gcs_port}..{last.gcs_port}, speed factor {args.speed_factor:g}"
        + (f", control port {args.control_port}" if control else "")
        + (f", radio range {args.radio_range_m:g} m" if radio else ""),
        file=sys.stderr,
        flush=True,
    )
    try:
        await stop.wait()
    finally:
        if control is not None:
            control.close()
        await fleet.stop()
    return 0


def _loop_factory() -> Callable[[], asyncio.AbstractEventLoop]:
    """uvloop's loop where it is installed: a fleet's datagrams cost its loop less (the
    controller's runner says the same, BENCHMARKS.md measures it); the vehicles' behaviour
    does not depend on the loop."""
    try:
        import uvloop
    except ImportError:
        return asyncio.new_event_loop
    return uvloop.new_event_loop


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.count < 1:
        print("--count must be >= 1", file=sys.stderr)
        return 2
    try:
        with asyncio.Runner(loop_factory=_loop_factory()) as runner:
            return runner.run(run(args))
    except (ValueError, OSError) as exc:
        print(f"sitl_stub: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
