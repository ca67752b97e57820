"""`swarmctl init` and `doctor`'s decisions, pure: what a listen heard, the mission written from
it, and the verdict lines (the real processes: tests/control/flight/test_init_doctor.py)."""

from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from swarmctl.core.geo import LocalFrame
from swarmctl.exchange.planfile import import_plan, read_plan
from swarmctl.mission import PX4_SITL_HOME
from swarmctl.setup.checks import layer_check, line, port_check, vehicle_checks
from swarmctl.setup.heard import PortHeard, Vehicle, note, parse_ports, port_problems
from swarmctl.setup.write import Found, layers, mission_text, plan_mission_text, template_text
from swarmctl.world import parse_world, validate_warnings

HOME = (PX4_SITL_HOME.lat_deg, PX4_SITL_HOME.lon_deg, PX4_SITL_HOME.alt_amsl_m)


def _decoded(sysid: int, build) -> object:  # type: ignore[no-untyped-def]
    mav = mavlink2.MAVLink(None, srcSystem=sysid, srcComponent=1)
    return mav.decode(bytearray(build(mav).pack(mav)))


def test_a_heartbeat_makes_a_vehicle_and_its_telemetry_fills_it():
    h = PortHeard(14540)
    note(h, _decoded(3, lambda m: m.home_position_encode(1, 2, 3, 0, 0, 0, [1, 0, 0, 0], 0, 0, 0)))
    assert h.vehicles == {}  # telemetry before a heartbeat is no vehicle yet
    note(h, _decoded(3, lambda m: m.heartbeat_encode(2, 12, 0, 0, 3)))
    note(h, _decoded(3, lambda m: m.home_position_encode(473977420, 85455940, 488000, 0, 0, 0, [1, 0, 0, 0],
                                                         0, 0, 0)))
    present = 0x20 | 0x10000000
    note(h, _decoded(3, lambda m: m.sys_status_encode(present, present, present, 0, 12000, -1, 87, 0, 0, 0, 0, 0, 0)))
    note(h, _decoded(3, lambda m: m.gps_raw_int_encode(0, 3, 0, 0, 0, 0, 0, 0, 0, 10)))
    v = h.vehicles[3]
    assert v.home_deg_m == pytest.approx(HOME) and v.battery_percent == 87 and v.has_gps
    assert v.sensors_ok and v.prearm_ok and v.complete
    # a sensor present and enabled but unhealthy, and PX4's pre-arm bit down
    note(h, _decoded(3, lambda m: m.sys_status_encode(present, present, 0, 0, 12000, -1, 87, 0, 0, 0, 0, 0, 0)))
    assert v.sensors_ok is False and v.prearm_ok is False
    note(h, _decoded(9, lambda m: m.heartbeat_encode(6, 8, 0, 0, 4)))  # a ground station: no vehicle
    assert list(h.vehicles) == [3]


def test_ports_parse_as_px4s_ranges_and_lists():
    assert parse_ports("14540-14544") == [14540, 14541, 14542, 14543, 14544]
    assert parse_ports("14540,14549") == [14540, 14549]
    for bad in ("x", "14545-14540", "0-3", "14540,14540", "1-300"):
        with pytest.raises(ValueError):
            parse_ports(bad)


def test_two_vehicles_on_a_port_and_one_sysid_on_two_ports_are_one_line_each():
    a, b = PortHeard(14549), PortHeard(14540)
    a.vehicles = {11: Vehicle(11), 12: Vehicle(12)}
    b.vehicles = {11: Vehicle(11)}
    lines = port_problems([a, b])
    assert lines == [
        "UDP 14549: 2 vehicles (sysids 11, 12) send to this one port: give each vehicle its own port (PX4 SITL "
        "sends every instance past the tenth to 14549)",
        "sysid 11 answers on UDP 14549, 14540: give each vehicle its own MAV_SYS_ID (PX4 parameter; PX4 SITL sets "
        "instance + 1)"]
    assert port_problems([b]) == []


@pytest.mark.parametrize("n", [1, 2, 5, 12, 60, 250])
def test_the_written_mission_validates_without_a_warning_for_any_fleet(n):
    frame = LocalFrame(*HOME)
    found = [Found(14540 + i, i + 1, frame.to_global(2.0 * i, 0.0, 0.0)) for i in range(n)]
    text = mission_text(found, source="a test")
    w = parse_world(text, "m.yaml")
    assert validate_warnings(w) == []
    m = w.mission
    assert [(u.sysid, u.url) for u in m.uavs] == [(i + 1, f"udpin://0.0.0.0:{14540 + i}") for i in range(n)]
    assert m.flight.altitude_m + (n - 1) * m.flight.layer_spacing_m <= m.flight.max_altitude_m
    # the origin and the base are the launch point: the homes' mean
    x, y, _ = LocalFrame(m.origin.lat_deg, m.origin.lon_deg, m.origin.alt_amsl_m).to_local(*found[0].launch_deg_m)
    assert (m.base.x_m, m.base.y_m) == (0, 0) and x == pytest.approx(-(n - 1), abs=0.05) and abs(y) < 0.05


def test_a_given_area_is_a_rectangle_centred_on_the_base():
    text = mission_text([Found(14540, 1, HOME)], source="t", area_m=(20.0, 30.0))
    assert "area: {polygon: [[-10.0, -15.0], [10.0, -15.0], [10.0, 15.0], [-10.0, 15.0]]}" in text
    assert parse_world(text).graph.n_nodes == 4 * 6


def test_layers_squeeze_under_the_ceiling():
    assert layers(5) == (10.0, 2.0)
    alt, spacing = layers(250)
    assert alt + 249 * spacing <= 120 and spacing > 0.4


def test_the_template_and_a_plan_mission_validate_without_a_warning():
    w = parse_world(template_text())
    assert validate_warnings(w) == [] and len(w.mission.uavs) == 5
    plan = import_plan(read_plan("missions/genoa_field.plan"), file="genoa_field.plan", name="genoa")
    o = plan["origin"]
    text = plan_mission_text([Found(24000 + i, 7 + i, (o["lat_deg"], o["lon_deg"], 50.0)) for i in range(5)], plan,
                             source="t")
    w = parse_world(text)
    assert validate_warnings(w) == [] and len(w.graph.polygons) == 2
    assert [u.sysid for u in w.mission.uavs] == [7, 8, 9, 10, 11] and len(w.mission.safety.rally_points) == 1
    # a plan's area is the operator's: too big for three, the written file gets validate's warning
    few = parse_world(plan_mission_text([Found(24000 + i, 7 + i, HOME) for i in range(3)], plan, source="t"))
    assert validate_warnings(few) == ["some nodes are more than 3 hops from the base and can never be covered"]


def _ready(sysid: int, where: tuple[float, float, float] = HOME, battery: float = 90.0) -> Vehicle:
    return Vehicle(sysid, home_deg_m=where, battery_percent=battery, gps_fix=3, sensors_ok=True, prearm_ok=True)


def _mission(n: int = 3):  # type: ignore[no-untyped-def]
    return parse_world(mission_text([Found(14540 + i, i + 1, HOME) for i in range(n)], source="t")).mission


def test_doctor_passes_ready_vehicles_and_names_each_problem_with_its_fix():
    m = _mission()
    far = LocalFrame(*HOME).to_global(0.0, 1200.0, 0.0)
    ports = {"uav1": PortHeard(14540, {1: _ready(1)}), "uav2": PortHeard(14541, {7: _ready(7)}),
             "uav3": PortHeard(14542, {3: _ready(3, far, battery=20.0)})}
    checks = vehicle_checks(m, ports)
    failed = [line(c) for c in checks if c.failed]
    assert not any(c.failed for c in checks if c.name.startswith("uav1"))
    assert failed == [
        "FAIL  uav2 (UDP 14541): sysid 7 answers, the mission says 2 (fix: set MAV_SYS_ID 2 on that vehicle, or "
        "sysid: 7 for uav2 in the mission)",
        "FAIL  uav3 (UDP 14542) place: stands 1.2 km from the base, bearing 0 deg (launch_radius_m 30) (fix: bring it "
        "to the base, or move the mission's origin / base to where the vehicles stand (`origin: auto`, or "
        "`swarmctl init --discover`))",
        "FAIL  uav3 (UDP 14542) battery: 20 %, at or under battery_leave_percent 25 %: it would be sent home at once "
        "(fix: charge or swap it)"]


def test_doctor_on_silence_no_gps_and_a_taken_port():
    m = _mission(2)
    no_gps = _ready(2)
    no_gps.gps_fix = 1
    checks = vehicle_checks(m, {"uav1": PortHeard(14540), "uav2": PortHeard(14541, {2: no_gps})})
    assert [c.name for c in checks if c.failed] == ["uav1 (UDP 14540)", "uav2 (UDP 14541) GPS"]
    taken = port_check("uav1", PortHeard(14540, bind_error="Address already in use"), "pid 42 (qgroundcontrol)")
    assert line(taken) == ("FAIL  uav1 port: UDP 14540 cannot be bound (Address already in use): held by pid 42 "
                           "(qgroundcontrol) (fix: stop that program (a ground station or another swarmctl), or give "
                           "this UAV another port)")
    assert layer_check(m).verdict == "ok"


def test_init_from_a_plan_without_vehicles_writes_px4_sitls_five_at_its_home(tmp_path, capsys):
    from swarmctl.cli import main

    out = tmp_path / "field.yaml"
    assert main(["init", "--plan", "missions/genoa_field.plan", "--out", str(out)]) == 0
    assert capsys.readouterr().err == ""
    assert main(["validate", str(out)]) == 0 and capsys.readouterr().err == ""
    m = parse_world(out.read_text()).mission
    assert (m.origin.lat_deg, m.origin.lon_deg) == (44.4056, 8.9463) and [u.sysid for u in m.uavs] == [1, 2, 3, 4, 5]
    assert main(["init", "--plan", "missions/genoa_field.plan", "--area-m", "5", "5", "--out", "x.yaml"]) == 2
    assert "not allowed with argument" in capsys.readouterr().err


def test_doctor_on_silence_and_a_serial_vehicle_exits_7_with_each_line(tmp_path, udp_ports, capsys):
    from swarmctl.cli import main

    (port,) = udp_ports(1)
    text = mission_text([Found(port, 1, HOME), Found(port + 1, 2, HOME)], source="t")
    text = text.replace(f'url: "udpin://0.0.0.0:{port + 1}"', 'url: "serial:///dev/ttyACM0:57600"')
    (tmp_path / "m.yaml").write_text(text)
    assert main(["doctor", str(tmp_path / "m.yaml"), "--listen-s", "3"]) == 7
    out = capsys.readouterr().out.splitlines()
    assert [ln for ln in out if ln.startswith(("FAIL", "note  uav"))] == [
        "note  uav2: serial:///dev/ttyACM0:57600: only udpin:// ports are checked",
        f"FAIL  uav1 (UDP {port}): no autopilot heartbeat heard (fix: start the vehicle, or make it send to UDP "
        f"{port} (PX4 SITL: instance i sends to 14540+i))"]
    assert out[-1] == f"doctor: {len(out) - 1} checks, 1 failed"
