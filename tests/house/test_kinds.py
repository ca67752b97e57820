"""Every test is `unit` or `flight` (tests/conftest.py): the rule gives each kind where it
should, a test marked both stops the run, and a unit test that opens a socket fails. Run on a
small tree of its own under the suite's own conftest, so the rule checked is the one in use."""

from __future__ import annotations

from pathlib import Path

import pytest

CONFTEST = Path(__file__).resolve().parents[1] / "conftest.py"

FILES = {
    "control/flight/test_in_flight_folder.py": "def test_flown():\n    pass\n",
    "mission/test_plain.py": "def test_pure():\n    pass\n",
    "mission/test_port.py": "def test_takes_a_port(udp_ports):\n    assert udp_ports(1)\n",
    "sim/test_declared.py": "import pytest\n\npytestmark = pytest.mark.flight\n\ndef test_declared():\n    pass\n",
}


@pytest.fixture
def tree(pytester: pytest.Pytester) -> pytest.Pytester:
    pytester.makeconftest(CONFTEST.read_text())
    pytester.makeini("[pytest]\nmarkers =\n    unit: u\n    flight: f\n")
    for name, text in FILES.items():
        path = pytester.path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return pytester


def _collected(tree: pytest.Pytester, mark: str) -> list[str]:
    result = tree.runpytest_subprocess("--collect-only", "-q", "-p", "no:cacheprovider", "-m", mark)
    return sorted(line for line in result.outlines if "::" in line)


def test_the_rule_gives_each_test_one_kind(tree: pytest.Pytester) -> None:
    assert _collected(tree, "unit") == ["mission/test_plain.py::test_pure"]
    assert _collected(tree, "flight") == ["control/flight/test_in_flight_folder.py::test_flown",
                                          "mission/test_port.py::test_takes_a_port",
                                          "sim/test_declared.py::test_declared"]


def test_a_test_marked_both_stops_the_run(tree: pytest.Pytester) -> None:
    (tree.path / "mission" / "test_both.py").write_text(
        "import pytest\n\n@pytest.mark.unit\n@pytest.mark.flight\ndef test_both():\n    pass\n")
    result = tree.runpytest_subprocess("--collect-only", "-q", "-p", "no:cacheprovider")
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    assert "mission/test_both.py::test_both" in result.stderr.str()


def test_a_unit_test_that_opens_a_socket_fails(tree: pytest.Pytester) -> None:
    (tree.path / "mission" / "test_sneaky.py").write_text(
        "import socket\n\ndef test_sneaky():\n    socket.socket(socket.AF_INET, socket.SOCK_DGRAM).close()\n")
    result = tree.runpytest_subprocess("-q", "-p", "no:cacheprovider", "mission/test_sneaky.py")
    result.assert_outcomes(failed=1)
    assert "a unit test opened a network socket" in result.stdout.str()
