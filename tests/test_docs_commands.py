"""Every command the user documentation shows is run, so the docs cannot drift from the CLI.

The ``bash`` blocks of the README, the quick start and the user guide are read line by line;
each ``flexitube …`` command (with or without ``.venv/bin/``) and each ``cp`` is run in a
scratch folder holding a copy of ``examples/``. Synopsis lines (with placeholders such as
``CASE.toml`` or ``[--out DIR]``) are not commands and are skipped. Time runs (``run``,
``demo``) use the synthetic engine of ``_fake_results``: this test checks that each
documented command and option exists and succeeds; the physics of the runs is tested
elsewhere. The linear analyses (``modes``, ``critical``) and the stability commands run for
real.
"""

from __future__ import annotations

import re
import shlex
import shutil
from pathlib import Path

import pytest

import _fake_results as fake
from flexitube.case import runner
from flexitube.cli import run

ROOT = Path(__file__).resolve().parents[1]
PAGES = ["README.md", "docs/quickstart.md", "docs/index.md", "docs/user/case-files.md",
         "docs/user/results.md", "docs/user/visualisation.md", "docs/user/performance.md"]
# a synopsis: an upper-case placeholder word or an optional [ … ] part
SYNOPSIS = re.compile(r"\[|\b[A-Z][A-Z_]+\b|\|")


def _commands(page: str) -> list[list[str]]:
    """The shell commands of the page's ``bash`` blocks (comments dropped, && split)."""
    text = (ROOT / page).read_text(encoding="utf-8")
    commands = []
    for block in re.findall(r"```bash\n(.*?)```", text, flags=re.S):
        for line in block.splitlines():
            line = line.split(" #")[0].strip()
            if not line or line.startswith("#"):
                continue
            for part in line.split("&&"):
                commands.append(shlex.split(part))
    return commands


def _documented() -> list[tuple[str, list[str]]]:
    found = []
    for page in PAGES:
        if not (ROOT / page).exists():
            continue
        for argv in _commands(page):
            head = Path(argv[0]).name
            if head == "flexitube" and not SYNOPSIS.search(" ".join(argv[1:])):
                found.append((page, ["flexitube", *argv[1:]]))
            elif head == "cp":
                found.append((page, argv))
    return found


DOCUMENTED = _documented()


def test_the_docs_show_commands_to_run():
    pages = {page for page, _ in DOCUMENTED}
    assert {"README.md", "docs/quickstart.md"} <= pages, pages
    assert len(DOCUMENTED) >= 10, DOCUMENTED


@pytest.fixture
def scratch(tmp_path, monkeypatch):
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("FLEXITUBE_CACHE_DIR", "")  # leave JAX's configuration alone
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.setattr(runner, "default_engine",
                        lambda case, **kw: fake.FakeEngine(t_end=min(case.run.duration, 1.0)))
    return tmp_path


@pytest.mark.parametrize("page", sorted({page for page, _ in DOCUMENTED}))
def test_every_documented_command_succeeds(page, scratch, capsys):
    # each page's commands in the order shown: later ones read what earlier ones wrote
    for where, argv in DOCUMENTED:
        if where != page:
            continue
        if argv[0] == "cp":
            shutil.copy(argv[1], argv[2])
            continue
        if argv[1] in ("plot", "animate", "view", "vtk") and not Path(argv[2]).exists():
            # a results command documented before (or without) the run it reads: make the run
            assert run(["run", "examples/garden_hose_flutter.toml", "--out", argv[2],
                        "-q"]) == 0
        code = run(argv[1:])
        captured = capsys.readouterr()
        assert code == 0, (page, argv, captured.err[-2000:])


def _blocks(page: str, language: str) -> list[str]:
    text = (ROOT / page).read_text(encoding="utf-8")
    return re.findall(rf"```{language}\n(.*?)```", text, flags=re.S)


def test_every_case_file_of_the_guide_is_valid(scratch, capsys):
    blocks = _blocks("docs/user/case-files.md", "toml")
    assert blocks
    for i, block in enumerate(blocks):
        path = scratch / f"guide_{i}.toml"
        path.write_text(block, encoding="utf-8")
        assert run(["check", str(path)]) == 0, (block, capsys.readouterr().err)


@pytest.mark.parametrize("page", ["docs/quickstart.md", "docs/user/results.md"])
def test_every_python_snippet_of_the_docs_runs(page, scratch, capsys):
    import matplotlib.pyplot as plt

    blocks = _blocks(page, "python")
    assert blocks
    # the snippets read the demo's results folder (the quick start's first command)
    assert run(["run", "examples/garden_hose_flutter.toml", "--out", "results/demo", "-q"]) == 0
    for block in blocks:
        exec(compile(block, page, "exec"), {"__name__": "__docs__"})
    plt.close("all")
