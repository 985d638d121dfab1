"""The README's quick start: exactly two one-line commands, and CI runs the second one."""

from conftest import REPO


def _quick_start_commands():
    text = (REPO / "README.md").read_text()
    block = text.split("## Quick start", 1)[1].split("```", 2)[1]
    return [line for line in block.splitlines() if line.strip()]


def test_quick_start_has_two_one_line_commands():
    commands = _quick_start_commands()
    assert len(commands) == 2
    run, test = commands
    assert "lvnav run scenarios/vv01_lares.yaml" in run
    assert "pytest" in test and "[test]" in test
    for c in commands:
        assert c.startswith("python3 -m venv .venv && ")


def test_ci_runs_the_readme_test_command():
    ci = (REPO / ".ci" / "run").read_text()
    assert "grep -m1 \"pytest\"" in ci and "README.md" in ci
    assert 'bash -c "$test_command"' in ci
    assert "rm -rf .venv" in ci
