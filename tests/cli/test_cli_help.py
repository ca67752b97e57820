"""The command line explains itself: every argument has help, --version works, mistyped
subcommands, options and mission keys get `did you mean`, sweeps of the chapter's loop say so."""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import pytest

from swarmctl.cli import main
from swarmctl.cli.app import _parser

REPO = Path(__file__).resolve().parents[2]


def _actions(parser: argparse.ArgumentParser, path: str = "swarmctl"):
    for a in parser._actions:
        if isinstance(a, argparse._HelpAction | argparse._VersionAction):
            continue
        if isinstance(a, argparse._SubParsersAction):
            helps = {c.dest: c.help for c in a._choices_actions}
            for name, sub in a.choices.items():
                yield f"{path} {name}", None, helps.get(name)
                yield from _actions(sub, f"{path} {name}")
            continue
        yield path, a, a.help


def test_every_subcommand_option_and_positional_has_help_with_its_default():
    missing, no_default = [], []
    for path, action, text in _actions(_parser()):
        name = path if action is None else f"{path} {action.option_strings or action.dest}"
        if not text:
            missing.append(name)
        elif (action is not None and action.option_strings and action.nargs != 0 and not action.required
              and "default" not in text):
            no_default.append(name)  # an option that takes a value says what happens without it
    assert missing == [] and no_default == []
    assert sum(1 for _ in _actions(_parser())) > 90  # the walk really went into every subcommand


def test_help_is_for_users_with_exit_codes_and_examples(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    assert "parse arguments" not in out  # the developer's docstring stays in the source
    assert out.split("\n\n")[1].startswith("swarmctl flies a swarm of PX4 quadcopters")
    assert "exit codes:\n  0  done" in out and "  7  doctor: at least one check failed" in out
    examples = out.split("examples:\n", 1)[1].strip().splitlines()
    assert len(examples) == 3 and all(e.strip().startswith("swarmctl ") for e in examples)


def test_version_is_the_installed_one():
    from importlib.metadata import version

    p = subprocess.run([sys.executable, "-m", "swarmctl", "--version"], capture_output=True, text=True, timeout=60)
    assert (p.returncode, p.stdout.strip()) == (0, f"swarmctl {version('swarmctl')}")


@pytest.mark.parametrize(("argv", "hint"), [
    (["vaildate", "m.yaml"], "did you mean validate?"),
    (["doctr"], "did you mean doctor?"),
    (["run", "m.yaml", "--max-rouns", "3"], "did you mean --max-rounds?"),
    (["simulate", "m.yaml", "--polcy", "chapter"], "did you mean --policy?"),
    (["bench", "planner", "--qiuck"], "did you mean --quick?"),
])
def test_a_mistyped_subcommand_or_option_gets_the_nearest_name(argv, hint, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].endswith(hint), err


def test_an_option_of_another_subcommand_is_not_suggested(capsys):
    # --plots belongs to simulate, not run: run's own nearest, or nothing
    assert main(["run", "m.yaml", "--plotz"]) == 2
    assert "--plots" not in capsys.readouterr().err


def test_a_mistyped_mission_key_gets_the_nearest_key(tmp_path, capsys):
    text = (REPO / "missions" / "demo.yaml").read_text().replace("speed_m_s: 5", "sped_m_s: 5")
    (tmp_path / "m.yaml").write_text(text)
    assert main(["validate", str(tmp_path / "m.yaml")]) == 2
    (err,) = capsys.readouterr().err.strip().splitlines()
    assert ": flight.sped_m_s: Extra inputs are not permitted (did you mean speed_m_s? allowed keys: " in err


@pytest.mark.parametrize("name", ["demo", "paper_70x70", "px4_sitl", "relay_3d"])
def test_the_bundled_missions_validate_without_a_warning(name, capsys):
    assert main(["validate", str(REPO / "missions" / f"{name}.yaml")]) == 0
    assert capsys.readouterr().err == ""


def test_the_bundled_patrol_validates_without_a_warning_and_its_sixth_uav_is_why(capsys, tmp_path):
    patrol = REPO / "missions" / "patrol_70x70.yaml"
    assert main(["validate", str(patrol)]) == 0
    out, err = capsys.readouterr()
    assert err == "" and ", 6 UAVs, max hop 5," in out
    # without uav6 the five batteries can only rotate together, and validate says what to add
    five = tmp_path / "five.yaml"
    five.write_text("".join(ln for ln in patrol.read_text().splitlines(keepends=True) if "id: uav6" not in ln))
    assert main(["validate", str(five)]) == 0
    (warning,) = capsys.readouterr().err.strip().splitlines()
    assert "warning: fleet: all 5 batteries rotate together" in warning and "fix, if that matters: 6 UAVs" in warning


def test_a_sweep_of_the_chapters_loop_says_so_above_its_table(capsys):
    demo = str(REPO / "missions" / "demo.yaml")
    assert main(["simulate", demo, "--policy", "chapter", "--no-progress"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("policy chapter: the chapter's loop as written") and "--policy lookahead" in lines[0]
    assert lines[1].split()[:3] == ["beta", "runs", "rounds"]
    assert main(["simulate", demo, "--no-progress"]) == 0
    assert capsys.readouterr().out.split()[0] == "beta"  # the product's own policy needs no note
