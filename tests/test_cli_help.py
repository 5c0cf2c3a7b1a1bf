"""The help pages and small conventions of the command line (no simulation, no JAX)."""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

import click
import pytest
import typer

from flexitube.cli import app, run, version
from flexitube.cli._typer import ORDER
from flexitube.cli.simulation import next_commands


def _commands(cmd=None, path=()):
    """(command path, click command) of every command and group of ``flexitube``."""
    cmd = cmd or typer.main.get_command(app)
    yield path, cmd
    for name, sub in getattr(cmd, "commands", {}).items():
        yield from _commands(sub, (*path, name))


def _help(capsys, *path) -> str:
    assert run([*path, "--help"]) == 0
    return capsys.readouterr().out


def _row(text: str, option: str) -> str:
    """The help-panel line of ``option`` (its first line)."""
    return next(line for line in text.splitlines() if re.search(rf"│ {option}\s", line))


def test_flags_show_no_type_and_options_with_values_do(capsys):
    for path, _ in _commands():
        assert "<bool>" not in _help(capsys, *path), path
    text = _help(capsys, "run")
    assert "<" not in _row(text, "--quiet") and "<" not in _row(text, "--help")
    assert "<path>" in _row(text, "--out")


def test_numeric_options_of_stability_are_typed_as_numbers(capsys):
    text = _help(capsys, "stability", "critical")
    for option in ("--beta", "--gamma", "--alpha", "--sigma", "--foundation", "--end-mass",
                   "--end-spring", "--tension", "--pressure", "--u-max"):
        assert "<float>" in _row(text, option), option
    assert "<int>" in _row(text, "--resolution")
    text = _help(capsys, "stability", "curve")
    assert "<float>" in _row(text, "--beta-min") and "<int>" in _row(text, "--points")
    text = _help(capsys, "stability", "dispersion")
    assert "<float>" in _row(text, "--k-max") and "<int>" in _row(text, "--points")
    # still parsed by the command, with the range in the message
    assert run(["stability", "critical", "--beta", "two"]) == 2
    assert "--beta: must be a number in [0, 1]" in capsys.readouterr().err


def test_help_texts_are_sentences():
    """Every command's and option's help starts with a capital and ends with a period."""
    for path, cmd in _commands():
        ctx = click.Context(cmd, info_name="flexitube")
        texts = [("(command)", cmd.help)] + [(p.name, p.help) for p in cmd.get_params(ctx)]
        for name, text in texts:
            first = (text or "").strip().split("\n\n")[0].strip()
            assert first[:1].isupper() and first.endswith("."), (path, name, first)


def test_commands_are_listed_in_the_order_of_work(capsys):
    text = _help(capsys)
    listed = re.findall(r"^│ (\w+) ", text[text.index("Commands"):], flags=re.M)
    assert listed == list(ORDER)
    assert set(ORDER) == set(typer.main.get_command(app).commands)


def test_version(capsys):
    assert run(["--version"]) == 0
    out = capsys.readouterr().out
    assert out == f"flexitube {version()}\n" and re.fullmatch(r"\d+\.\d+.*", version())


def test_help_and_version_do_not_import_jax():
    probe = ("import sys; from flexitube.cli import run\n"
             "for argv in (['--version'], ['--help'], ['run', '--help'], "
             "['stability', 'critical', '--help']):\n"
             "    assert run(argv) == 0\n"
             "assert 'jax' not in sys.modules, 'jax imported'\n")
    p = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 0, p.stderr


def test_check_echoes_the_file_name_as_typed(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "My Hose.toml").write_text('title = "t"\n[fluid]\nspeed = 1.0\n')
    assert run(["check", "./My Hose.toml"]) == 0
    assert capsys.readouterr().out.startswith("./My Hose.toml: valid. t\n")


@pytest.mark.parametrize("directory", ["results/hose", "/tmp/my results/it's [1]"])
def test_next_commands_paste_into_a_shell(directory):
    lines = next_commands(Path(directory))
    assert [shlex.split(line) for line in lines] == [
        ["flexitube", "plot", directory, "--what", "snapshots"], ["flexitube", "view", directory]]
