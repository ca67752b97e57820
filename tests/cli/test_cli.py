"""The `swarmctl` command line: validate, simulate's JSON, sweeps, logs, plots and usage errors."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from swarmctl.cli import main
from swarmctl.sim.seeds import parse_seeds

REPO = Path(__file__).resolve().parents[2]
DEMO = REPO / "missions" / "demo.yaml"
PAPER = REPO / "missions" / "paper_70x70.yaml"

JSON_KEYS = ["beta", "seed", "policy", "solver", "rounds", "covered", "max_visits", "avg_visits",
             "comm_cost_mean", "comm_cost_max", "bottleneck_max", "lower_bound",
             # issue #13: time, idleness and battery rotation, after the original keys
             "mission_s", "idleness_mean_rounds", "idleness_max_rounds", "idleness_max_s", "revisit_ok_fraction",
             "leaves", "rejoins"]


def test_validate_prints_ok(capsys):
    assert main(["validate", str(DEMO)]) == 0
    out = capsys.readouterr()
    assert out.out.splitlines() == [
        f"{DEMO}: ok: demo-30x30: 35 nodes, 418 edges, 1 obstacles, 5 UAVs, max hop 4, lower bound 7 rounds"]
    assert out.err == ""  # its links hold in the air (test_link_reach)


def test_simulate_json_has_exactly_the_issue_keys(capsys):
    assert main(["simulate", str(DEMO), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert list(doc) == ["results"]
    (row,) = doc["results"]
    assert list(row) == JSON_KEYS
    assert row["policy"] == "reach-cheap"  # demo.yaml names no policy: the default
    assert row["covered"] is True and row["rounds"] >= row["lower_bound"] == 7
    assert isinstance(row["rounds"], int) and isinstance(row["avg_visits"], float)


def test_seed_range_gives_one_run_per_seed_and_beta(capsys):
    assert main(["simulate", str(DEMO), "--seeds", "0-2", "--beta", "0", "1", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["results"]
    assert [(r["beta"], r["seed"]) for r in rows] == [(b, s) for b in (0.0, 1.0) for s in (0, 1, 2)]


def test_table_prints_one_row_per_beta(capsys):
    assert main(["simulate", str(DEMO), "--seeds", "0-2", "--beta", "0", "0.5", "--no-progress"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ["beta", "runs", "rounds", "covered", "max_vis", "avg_vis", "cost_mean",
                                "cost_max", "worst_link", "lower_bnd"]
    assert [line.split()[:2] for line in lines[1:]] == [["0", "3"], ["0.5", "3"]]
    assert all(line.split()[3] == "100%" for line in lines[1:])


def test_sweep_log_writes_one_file_per_run(tmp_path, capsys):
    log = tmp_path / "logs" / "run.jsonl"
    assert main(["simulate", str(DEMO), "--seeds", "0-1", "--beta", "0.5", "1", "--log", str(log),
                 "--json", "--jobs", "2"]) == 0
    rows = json.loads(capsys.readouterr().out)["results"]
    names = sorted(p.name for p in log.parent.iterdir())
    assert names == ["run-b0.5-s0.jsonl", "run-b0.5-s1.jsonl", "run-b1-s0.jsonl", "run-b1-s1.jsonl"]
    for r in rows:
        lines = (log.parent / f"run-b{r['beta']:g}-s{r['seed']}.jsonl").read_text().splitlines()
        header, summary = json.loads(lines[0]), json.loads(lines[-1])
        assert header["beta"] == r["beta"] and header["seed"] == r["seed"]  # planner seed = 0 + offset
        assert summary["rounds"] == r["rounds"] == len(lines) - 2


def test_single_run_log_uses_the_given_name(tmp_path, capsys):
    log = tmp_path / "one.jsonl"
    assert main(["simulate", str(DEMO), "--log", str(log)]) == 0
    assert [p.name for p in tmp_path.iterdir()] == ["one.jsonl"]


def test_seed_offsets_give_different_maps(capsys):
    assert main(["simulate", str(PAPER), "--policy", "lookahead", "--seeds", "0-2", "--max-rounds", "1",
                 "--json"]) == 3  # one round covers nothing: exit 3 (not covered)
    rows = json.loads(capsys.readouterr().out)["results"]
    assert len({r["lower_bound"] for r in rows}) > 1
    assert all(r["covered"] is False and r["rounds"] == 1 for r in rows)


def test_plots_writes_pngs(tmp_path, capsys):
    plots = tmp_path / "figs"
    assert main(["simulate", str(DEMO), "--beta", "0", "1", "--seeds", "0-1", "--plots", str(plots)]) == 0
    names = sorted(p.name for p in plots.iterdir())
    assert names == ["chain-cost-b0-s0.png", "chain-cost-b1-s0.png", "visits-b0-s0.png", "visits-b1-s0.png"]
    for p in plots.iterdir():
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 5000


@pytest.mark.parametrize("seeds, message", [
    ("x", "--seeds: 'x' is not a seed list (e.g. 3, 0-9, 0,2,5)"),
    ("3-1", "--seeds: '3-1' is not a seed list (e.g. 3, 0-9, 0,2,5)"),
    ("", "--seeds: '' is not a seed list (e.g. 3, 0-9, 0,2,5)"),
    ("0-", "--seeds: '0-' is not a seed list (e.g. 3, 0-9, 0,2,5)"),
    ("-1", "--seeds: '-1' has a negative seed (seeds are >= 0)"),
    ("1,1", "--seeds: '1,1' names a seed twice (each seed once)"),
])
def test_bad_seeds_exit_2_with_a_clear_message(seeds, message, capsys):
    assert main(["simulate", str(DEMO), f"--seeds={seeds}"]) == 2
    out = capsys.readouterr()
    assert out.err.splitlines() == [f"swarmctl simulate: {message}"]
    assert out.out == ""


def test_parse_seeds_forms():
    assert parse_seeds("3") == [3]
    assert parse_seeds("0-9") == list(range(10))
    assert parse_seeds("0,2,5") == [0, 2, 5]
    assert parse_seeds("1-3, 7") == [1, 2, 3, 7]


@pytest.mark.parametrize("argv, message", [
    (["--beta", "-1"], "swarmctl simulate: --beta: values must be finite and >= 0"),
    (["--beta", "nan"], "swarmctl simulate: --beta: values must be finite and >= 0"),
    (["--beta", "1", "1"], "swarmctl simulate: --beta: a value given twice (each beta once)"),
    (["--max-rounds", "0"], "swarmctl simulate: --max-rounds: must be >= 1"),
    (["--min-visits", "0"], "swarmctl simulate: --min-visits: must be >= 1"),
    (["--jobs", "0"], "swarmctl simulate: --jobs: must be >= 1"),
])
def test_bad_options_exit_2(argv, message, capsys):
    assert main(["simulate", str(DEMO), *argv]) == 2
    assert capsys.readouterr().err.splitlines() == [message]


@pytest.mark.parametrize("argv", [[], ["simulate"], ["simulate", str(DEMO), "--policy", "greedy"],
                                  ["frobnicate"], ["simulate", str(DEMO), "--beta", "x"]])
def test_argparse_errors_exit_2(argv, capsys):
    assert main(argv) == 2
    assert "usage:" in capsys.readouterr().err


def test_a_seed_whose_map_cannot_be_built_is_exit_2(monkeypatch, tmp_path, capsys):
    import swarmctl.world as world

    real = world.mission_boxes

    def boxes(mission, seed_offset=0):
        if seed_offset == 1:
            raise ValueError("cannot place box 0 clear of (2.5, 2.5)")
        return real(mission, seed_offset)

    monkeypatch.setattr(world, "mission_boxes", boxes)
    assert main(["simulate", str(DEMO), "--seeds", "0-1"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err == [f"{DEMO}: obstacles: cannot build the map: seed offset 1: cannot place box 0 clear of "
                   "(2.5, 2.5) (other seeds, or fewer / smaller random obstacles)"]


def test_console_script_runs_as_a_process(tmp_path):
    """The installed entry point, as a newcomer runs it: exit codes cross the process boundary."""
    ok = subprocess.run([sys.executable, "-m", "swarmctl", "simulate", str(DEMO), "--json"],
                        capture_output=True, text=True, timeout=60)
    assert ok.returncode == 0, ok.stderr
    assert json.loads(ok.stdout)["results"][0]["covered"] is True
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: [\n")
    res = subprocess.run([sys.executable, "-m", "swarmctl", "validate", str(bad)], capture_output=True,
                         text=True, timeout=60)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert res.stderr.startswith(f"{bad}:")


def test_validate_warns_about_nodes_beyond_reach(tmp_path, capsys):
    # a 40 m corridor, 5 m grid, 6 m radio range: hop = node index 0..7, but only 3 UAVs
    text = DEMO.read_text()
    text = text.replace("area: {width_m: 30, height_m: 30}", "area: {width_m: 40, height_m: 5}")
    text = text.replace("comm: {range_m: 19, base_antenna_m: 9,", "comm: {range_m: 6, link_model: horizontal,")
    text = "".join(line for line in text.splitlines(True)
                   if not line.startswith(("obstacles:", "  boxes:", "targets:", "  - {id: uav4", "  - {id: uav5")))
    path = tmp_path / "corridor.yaml"
    path.write_text(text)
    assert main(["validate", str(path)]) == 0
    out = capsys.readouterr()
    assert "8 nodes" in out.out and "max hop 7" in out.out
    hops = [e for e in out.err.splitlines() if "link_model" not in e]
    assert hops == [f"{path}: warning: some nodes are more than 3 hops from the base and can "
                                    "never be covered"]
    # and the simulator covers the 3 reachable targets, not the unreachable 4
    assert main(["simulate", str(path), "--json"]) == 0
    row = json.loads(capsys.readouterr().out)["results"][0]
    assert row["covered"] is True and row["lower_bound"] == row["rounds"] == 1  # one chain 1-2-3


def test_the_help_text_exit_table_is_the_exit_code_module():
    import swarmctl.cli.app as cli
    from swarmctl.errors import ExitCode, help_table

    table = cli.__doc__.split("Exit codes", 1)[1].split("\n", 1)[1].rstrip("\n")
    assert table == help_table()
    assert [int(c) for c in ExitCode] == [0, 1, 2, 3, 4, 5, 6, 7, 130]  # scripts rely on these numbers
    assert all(c.__doc__ for c in ExitCode)
