"""`swarmctl init` and `swarmctl doctor` as a new user runs them: real processes, stub vehicles
(`python -m sitl_stub`, PX4's multi-vehicle conventions: sysid i+1 sending to base+i, at PX4
SITL's default home), the real `mavsdk` flying the mission init wrote."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml

from swarmctl.core.geo import LocalFrame
from swarmctl.exchange.planfile import import_plan, read_plan
from swarmctl.mission import PX4_SITL_HOME
from swarmctl.world import parse_world

pytestmark = [pytest.mark.slow, pytest.mark.timeout(240)]
REPO = Path(__file__).resolve().parents[3]
ENV = {**os.environ, "PYTHONPATH": str(REPO)}


@contextlib.contextmanager
def stubs(*fleets: list[str]) -> Iterator[None]:
    """One `python -m sitl_stub` per argument list, stopped (SIGINT) at the end."""
    procs = [subprocess.Popen([sys.executable, "-m", "sitl_stub", *args], cwd=REPO, env=ENV,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL) for args in fleets]
    try:
        yield
    finally:
        for p in procs:
            p.send_signal(signal.SIGINT)
        for p in procs:
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def swarmctl(*args: str, timeout_s: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "swarmctl", *args], cwd=REPO, env=ENV, capture_output=True,
                          text=True, timeout=timeout_s)


def test_init_from_five_vehicles_then_doctor_then_run_to_coverage(tmp_path, udp_ports):
    base = udp_ports(5, consecutive=True)[0]
    out = tmp_path / "m.yaml"
    with stubs(["--count", "5", "--base-port", str(base), "--speed-factor", "5"]):
        init = swarmctl("init", "--discover", f"{base}-{base + 4}", "--area-m", "20", "20", "--out", str(out))
        assert init.returncode == 0, init.stderr
        assert init.stdout.startswith(f"{out}: fleet: 5 UAVs, 16 nodes"), init.stdout
        assert "vehicles heard" in init.stderr and "warning" not in init.stderr, init.stderr
        for sysid in range(1, 6):  # the table: port, sysid, home at PX4 SITL's default
            assert any(row.split("│")[1:3] == [f" {base + sysid - 1} ".ljust(10), f" {sysid} ".ljust(7)]
                       for row in init.stderr.splitlines() if "│" in row), init.stderr
        m = yaml.safe_load(out.read_text())
        assert [(u["sysid"], u["url"]) for u in m["uavs"]] == [(i + 1, f"udpin://0.0.0.0:{base + i}") for i in range(5)]
        o = m["origin"]  # the launch point: the stub stands vehicle i 2 m east of PX4's home
        east, north, _ = LocalFrame(PX4_SITL_HOME.lat_deg, PX4_SITL_HOME.lon_deg, 488.0).to_local(
            o["lat_deg"], o["lon_deg"], 488.0)
        assert (east, north) == pytest.approx((4.0, 0.0), abs=0.05)

        validate = swarmctl("validate", str(out))
        assert (validate.returncode, validate.stderr) == (0, "")

        doctor = swarmctl("doctor", str(out))
        assert doctor.returncode == 0, doctor.stdout
        assert not [ln for ln in doctor.stdout.splitlines() if ln.startswith("FAIL")]
        for i in range(1, 6):
            assert f"ok    uav{i} (UDP {base + i - 1}): sysid {i} answers" in doctor.stdout

        run = swarmctl("run", str(out), "--speed-factor", "5", "--quiet", "--log", str(tmp_path / "run.jsonl"))
        assert run.returncode == 0, run.stderr
        summary = yaml.safe_load((tmp_path / "run.jsonl").read_text().splitlines()[-1])
        assert summary["covered"] is True and sorted(summary["landed"]) == [f"uav{i}" for i in range(1, 6)]


def test_init_from_vehicles_and_a_qgc_plan_validates_clean_and_flies_the_plans_area(tmp_path, udp_ports):
    plan_file = REPO / "missions" / "genoa_field.plan"
    plan = import_plan(read_plan(plan_file), file=str(plan_file), name=plan_file.stem)
    o = plan["origin"]
    base = udp_ports(5, consecutive=True)[0]
    out = tmp_path / "field.yaml"
    # the five stand at the plan's planned home, with sysids PX4 SITL's fallback (1-5) would not give
    with stubs(["--count", "5", "--base-port", str(base), "--sysid-start", "7", "--speed-factor", "5",
                "--home", f"{o['lat_deg']},{o['lon_deg']},{o['alt_amsl_m']}"]):
        init = swarmctl("init", "--discover", f"{base}-{base + 4}", "--plan", str(plan_file), "--out", str(out))
        assert init.returncode == 0, init.stderr
        assert "vehicles heard" in init.stderr and "warning" not in init.stderr, init.stderr

        m = yaml.safe_load(out.read_text())
        assert [(u["sysid"], u["url"]) for u in m["uavs"]] == [(7 + i, f"udpin://0.0.0.0:{base + i}") for i in range(5)]
        # the area, obstacles, base, origin and rally point are the plan's, not init's default square
        assert m["area"] == plan["area"] and "polygon" in m["area"]
        assert m["obstacles"] == plan["obstacles"] and len(m["obstacles"]["polygons"]) == 2
        assert (m["origin"], m["base"]) == (plan["origin"], plan["base"])
        assert m["safety"]["rally_points"] == plan["safety"]["rally_points"]

        validate = swarmctl("validate", str(out))
        assert (validate.returncode, validate.stderr) == (0, "")

        run = swarmctl("run", str(out), "--speed-factor", "5", "--max-rounds", "3", "--quiet",
                       "--log", str(tmp_path / "run.jsonl"))
        assert run.returncode == 3, run.stderr  # the round cap, before coverage: EXIT_UNCOVERED
        records = [yaml.safe_load(ln) for ln in (tmp_path / "run.jsonl").read_text().splitlines()]
        summary = records[-1]
        assert (summary["type"], summary["rounds"], summary["covered"]) == ("summary", 3, False), summary
        assert sorted(summary["landed"]) == [f"uav{i}" for i in range(1, 6)]
        assert len([r for r in records if r.get("type") == "round"]) == 3
        # the visits are counted on the plan's field, node for node
        nodes = parse_world(out.read_text()).graph.n_nodes
        assert init.stdout.startswith(f"{out}: genoa_field: 5 UAVs, {nodes} nodes")
        assert len(summary["counts"]) == nodes and sum(summary["counts"].values()) > 0


def test_doctor_names_a_taken_port_a_wrong_sysid_and_a_vehicle_far_from_the_base(tmp_path, udp_ports):
    base = udp_ports(5, consecutive=True)[0]
    far = LocalFrame(PX4_SITL_HOME.lat_deg, PX4_SITL_HOME.lon_deg, 488.0).to_global(0.0, 400.0, 0.0)
    out = tmp_path / "m.yaml"
    with stubs(["--count", "4", "--base-port", str(base)],
               ["--count", "1", "--base-port", str(base + 4), "--sysid-start", "5", "--home", "{},{},{}".format(*far)]):
        # the mission as init writes it for the four near the home, plus the far fifth
        assert swarmctl("init", "--discover", f"{base}-{base + 3}", "--area-m", "20", "20", "--out",
                        str(out)).returncode == 0
        m = yaml.safe_load(out.read_text())
        m["uavs"][1]["sysid"] = 9  # the vehicle on uav2's port is sysid 2
        m["uavs"].append({"id": "uav5", "sysid": 5, "url": f"udpin://0.0.0.0:{base + 4}"})
        taken_port = udp_ports(1)[0]
        m["uavs"].append({"id": "uav6", "sysid": 6, "url": f"udpin://0.0.0.0:{taken_port}"})
        out.write_text(yaml.safe_dump(m, sort_keys=False))
        # init over all five writes the file, and says that these do not stand together
        spread = swarmctl("init", "--discover", f"{base}-{base + 4}", "--out", str(tmp_path / "all.yaml"))
        assert spread.returncode == 0, spread.stderr
        warned = [ln for ln in spread.stderr.splitlines() if ln.startswith(f"{tmp_path / 'all.yaml'}: warning: FAIL")]
        assert len(warned) == 5 and all(") place: stands " in ln for ln in warned), spread.stderr
        holder = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        holder.bind(("0.0.0.0", taken_port))  # another program holds uav6's port
        try:
            doctor = swarmctl("doctor", str(out))
        finally:
            holder.close()
    assert doctor.returncode == 7, doctor.stdout
    failed = [ln for ln in doctor.stdout.splitlines() if ln.startswith("FAIL")]
    assert len(failed) == 3, doctor.stdout
    assert failed[1:] == [
        f"FAIL  uav2 (UDP {base + 1}): sysid 2 answers, the mission says 9 (fix: set MAV_SYS_ID 9 on that vehicle, "
        "or sysid: 2 for uav2 in the mission)",
        f"FAIL  uav5 (UDP {base + 4}) place: stands 400 m from the base, bearing 0 deg (launch_radius_m 30) (fix: "
        "bring it to the base, or move the mission's origin / base to where the vehicles stand (`origin: auto`, or "
        "`swarmctl init --discover`))"]
    # the holder is this test's process (its command line is whatever pytest was called with)
    assert failed[0].startswith(f"FAIL  uav6 port: UDP {taken_port} cannot be bound (Address already in use): "
                                f"held by pid {os.getpid()} ("), failed[0]
    assert failed[0].endswith("(fix: stop that program (a ground station or another swarmctl), or give this UAV "
                              "another port)")
    assert doctor.stdout.splitlines()[-1] == f"doctor: {doctor.stdout.count(chr(10)) - 1} checks, 3 failed"


def test_init_refuses_two_vehicles_on_one_port_and_one_sysid_on_two(tmp_path, udp_ports):
    base = udp_ports(2, consecutive=True)[0]
    with stubs(["--count", "1", "--base-port", str(base)],
               ["--count", "1", "--base-port", str(base), "--sysid-start", "2"],
               ["--count", "1", "--base-port", str(base + 1), "--spacing-m", "3"]):
        init = swarmctl("init", "--discover", f"{base}-{base + 1}", "--out", str(tmp_path / "m.yaml"))
    assert init.returncode == 4, init.stderr
    lines = [ln for ln in init.stderr.splitlines() if ln.startswith("swarmctl init:")]
    assert lines == [
        f"swarmctl init: UDP {base}: 2 vehicles (sysids 1, 2) send to this one port: give each vehicle its own port "
        "(PX4 SITL sends every instance past the tenth to 14549)",
        f"swarmctl init: sysid 1 answers on UDP {base}, {base + 1}: give each vehicle its own MAV_SYS_ID (PX4 "
        "parameter; PX4 SITL sets instance + 1)"]
    assert not (tmp_path / "m.yaml").exists()


def test_init_with_nobody_there_or_a_taken_port_says_so_in_one_line(tmp_path, udp_ports):
    (port,) = udp_ports(1)
    quiet = swarmctl("init", "--discover", str(port), "--out", str(tmp_path / "m.yaml"))
    assert quiet.returncode == 4
    assert quiet.stderr.splitlines()[-1] == (f"swarmctl init: no autopilot heard on UDP {port} in 8 s (start the "
                                             "vehicles or PX4 SITL first; PX4 instance i sends to 14540+i)")
    holder = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    holder.bind(("0.0.0.0", port))
    try:
        taken = swarmctl("init", "--discover", str(port), "--out", str(tmp_path / "m.yaml"))
    finally:
        holder.close()
    assert taken.returncode == 4
    assert taken.stderr.splitlines()[-1].startswith(f"swarmctl init: UDP {port}: cannot listen (Address already in "
                                                    "use): another program holds it")
    template = swarmctl("init", "--out", str(tmp_path / "t.yaml"))  # no --discover: the commented template
    assert template.returncode == 0 and swarmctl("validate", str(tmp_path / "t.yaml")).stderr == ""
    again = swarmctl("init", "--out", str(tmp_path / "t.yaml"))
    assert (again.returncode, again.stderr.strip()) == (2, f"swarmctl init: --out: {tmp_path / 't.yaml'} exists "
                                                           "(remove it or name another file)")
