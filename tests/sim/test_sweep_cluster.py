"""`swarmctl simulate --cluster`: a sweep on a Dask distributed scheduler gives the results and
the log files of a local run, byte for byte. The cluster is a real one (scheduler and worker
talking TCP on loopback), in this process to start fast."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from swarmctl.cli import main
from swarmctl.sim import sweep

distributed = pytest.importorskip("distributed")

pytestmark = pytest.mark.flight  # a real scheduler on loopback TCP: sockets, so not a unit test

MISSION = str(Path(__file__).resolve().parents[2] / "missions" / "paper_70x70.yaml")
SWEEP = [MISSION, "--beta", "0", "1", "--seeds", "0-1", "--max-rounds", "12", "--policy", "lookahead",
         "--solver", "exact", "--json", "--no-progress"]


@pytest.fixture(scope="module")
def scheduler():
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, protocol="tcp://",
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        yield cluster.scheduler_address


def run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, dict, str]:
    code = main(["simulate", *argv])
    out, err = capsys.readouterr()
    return code, json.loads(out) if out.strip() else {}, err


def logs(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_a_cluster_sweep_gives_the_local_results_and_logs(scheduler, tmp_path, capsys):
    code_local, local, _ = run([*SWEEP, "--log", str(tmp_path / "local" / "run.jsonl")], capsys)
    code_cluster, remote, err = run([*SWEEP, "--log", str(tmp_path / "cluster" / "run.jsonl"),
                                     "--cluster", scheduler], capsys)
    assert code_cluster == code_local, err
    assert remote == local
    assert len(local["results"]) == 4
    local_logs, cluster_logs = logs(tmp_path / "local"), logs(tmp_path / "cluster")
    assert sorted(cluster_logs) == ["run-b0-s0.jsonl", "run-b0-s1.jsonl", "run-b1-s0.jsonl", "run-b1-s1.jsonl"]
    assert cluster_logs == local_logs
    assert all(b'"type":"summary"' in text for text in cluster_logs.values())


def test_cluster_and_jobs_are_one_or_the_other(scheduler, capsys):
    code, _, err = run([*SWEEP, "--cluster", scheduler, "--jobs", "2"], capsys)
    assert code == 2
    assert "swarmctl simulate: --cluster: runs on the cluster's workers; leave out --jobs" in err


def test_an_unreachable_scheduler_is_a_clear_runtime_error(monkeypatch, udp_ports, capsys):
    monkeypatch.setattr(sweep, "CLUSTER_TIMEOUT_S", 1.0)
    port = udp_ports(1)[0]  # a port nobody listens on over TCP a moment ago
    code, _, err = run([*SWEEP, "--cluster", f"tcp://127.0.0.1:{port}"], capsys)
    assert code == 1
    assert err.startswith(f"swarmctl simulate: --cluster: cannot reach the scheduler at tcp://127.0.0.1:{port}")
