"""mkdocs hooks: generated reference pages and the navigation (see mkdocs.yml).

* ``docs/reference/case-file.md`` from :mod:`flexitube.case.schema` and
  ``docs/reference/results.md`` from :mod:`flexitube.io.schema` are regenerated at every
  build (written only when they change, so ``mkdocs serve`` does not loop);
* ``docs/user/tutorial.md`` from ``examples/tutorial.py`` (text and code cells), likewise;
* the navigation lists the pages that exist: theory pages (``docs/theory/*.md``, written by
  the module owners) and the validation report are picked up when present.
"""

from __future__ import annotations

import re
from pathlib import Path

DOCS = Path(__file__).parent


def _write_if_changed(path: Path, text: str) -> None:
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")


def generate_references() -> None:
    """Write the case-file and results reference pages from the schemas."""
    from flexitube.case.reference import markdown as case_markdown
    from flexitube.io.schema import DIMENSIONS, GLOBAL_UNITS, markdown_table

    units = ", ".join(f'`{k}_units = "{u}"`' for k, u in GLOBAL_UNITS.items())
    units += ', `inflow_units = "m s-1"` or `"m3 s-1"`'

    _write_if_changed(DOCS / "reference" / "case-file.md", case_markdown())
    dims = "\n".join(f"| `{k}` | {v} |" for k, v in DIMENSIONS.items())
    results = (
        "# Results reference\n\n"
        "<!-- generated from flexitube.io.schema by docs/hooks.py; do not edit -->\n\n"
        "`results.nc` (netCDF4, read it with `flexitube.load(path)` or "
        "`xarray.open_dataset`) holds these variables, each with `units`, `long_name` and "
        "`description` attributes. Variables a case does not have (no fluid: no pressure) "
        "are left out.\n\n"
        "## Dimensions\n\n| dimension | meaning |\n|---|---|\n" + dims + "\n\n"
        "## Variables\n\n" + markdown_table() + "\n\n"
        "## Global attributes\n\n"
        "| attribute | meaning |\n|---|---|\n"
        "| `case_toml` | the case file as written |\n"
        "| `case_resolved` | the case with every default filled in (TOML) |\n"
        "| `case_overrides` | the `--set KEY=VALUE` overrides applied to the file, one per "
        "line (empty: none) |\n"
        "| `flexitube_version`, `source` | the version that wrote the file |\n"
        "| `status` | `running` while the run writes, then `completed`, `interrupted` or "
        "`failed` (with `error`) |\n"
        "| `saved_states`, `created`, `finished`, `wall_time_s` | bookkeeping |\n"
        "| `case_sha256` | SHA-256 of the resolved case (without `output.directory`): "
        "`--resume` continues a run only with the same case |\n"
        "| `resumed_from_time_s`, `resumed_at` | a resumed run: the simulated time (s) its "
        "last resume continued from, and when (UTC) |\n"
        "| `summary`, `summary_kind`, `summary_frequency_hz`, `summary_amplitude_m` | what "
        "happened (see [Running and results](../user/results.md#the-summary)) |\n"
        "| `tube_length`, `display_radius`, `flow_area0`, `topology`, `boundary_*` | what the "
        "plots and the viewer need |\n"
        "| `fluid_density`, `inflow`, `inflow_kind` | the fluid, and the prescribed inflow at "
        "the end of its schedule: a speed (`inflow_kind = \"speed\"`) or a volume flux "
        "(`\"flux\"`) |\n"
        "| `time_step_s`, `save_every_steps`, `elements`, `integrator` | the discretisation |\n"
        "\nUnits: a numeric attribute names its unit in a suffix (`wall_time_s`, "
        "`summary_frequency_hz`) or has a companion attribute `<name>_units` in UDUNITS "
        "syntax, as the variables' `units`: " + units + ".\n"
    )
    _write_if_changed(DOCS / "reference" / "results.md", results)


TUTORIAL_SCRIPT = DOCS.parent / "examples" / "tutorial.py"


def tutorial_markdown(script: str) -> str:
    """``docs/user/tutorial.md`` from the tutorial script (notebook "percent" format): its
    ``# %% [markdown]`` cells as text, its code cells as Python blocks, so that the page reads
    as the notebook does, also where no snippet is expanded (the repository host)."""
    cells: list[tuple[str, list[str]]] = []
    for line in script.splitlines():
        if line.startswith("# %%"):
            cells.append(("markdown" if "[markdown]" in line else "code", []))
        elif cells:
            cells[-1][1].append(line)
    parts = []
    for kind, lines in cells:
        if kind == "markdown":
            text = "\n".join(re.sub(r"^# ?", "", x) if x.startswith("#") else x for x in lines)
        else:
            code = "\n".join(x.replace("  # noqa: E402", "") for x in lines).strip("\n")
            text = f"```python\n{code}\n```" if code else ""
        if text.strip():
            parts.append(text.strip("\n"))
    title, *rest = parts  # the first cell is the title and its introduction
    head, _, intro = title.partition("\n")
    note = ("<!-- generated from examples/tutorial.py by docs/hooks.py; do not edit -->\n\n"
            "This page is the script `examples/tutorial.py`: its text cells, then each code "
            "cell as it runs, top to bottom (in VS Code or JupyterLab with jupytext the script "
            "opens as this notebook).")
    return "\n\n".join([head, note, intro.strip(), *rest]) + "\n"


def generate_tutorial() -> None:
    """Write ``docs/user/tutorial.md`` from ``examples/tutorial.py``."""
    _write_if_changed(DOCS / "user" / "tutorial.md",
                      tutorial_markdown(TUTORIAL_SCRIPT.read_text(encoding="utf-8")))


def _title(path: Path) -> str:
    for line in path.read_text(encoding="utf-8").splitlines():
        m = re.match(r"#\s+(.+)", line)
        if m:
            return m.group(1).strip()
    return path.stem.replace("-", " ").replace("_", " ").capitalize()


def _pages(folder: str) -> list:
    return [{_title(p): p.relative_to(DOCS).as_posix()}
            for p in sorted((DOCS / folder).glob("*.md"))]


def navigation() -> list:
    """The site navigation, listing only pages that exist."""
    nav: list = [{"Home": "index.md"}, {"Quick start": "quickstart.md"}]
    nav.append({"User guide": [
        {"Case files": "user/case-files.md"},
        {"Running and results": "user/results.md"},
        {"Plots, animations, viewer": "user/visualisation.md"},
        {"Sweeps and Monte Carlo": "user/sweeps.md"},
        {"Tutorial": "user/tutorial.md"},
        {"Performance": "user/performance.md"},
    ]})
    nav.append({"Gallery": "gallery/index.md"})
    nav.append({"Reference": [{"Case file": "reference/case-file.md"},
                              {"Results file": "reference/results.md"}]})
    theory = _pages("theory")
    if theory:
        nav.append({"Theory": theory})
    if (DOCS / "validation.md").exists():
        nav.append({"Validation": "validation.md"})
    dev = _pages("dev")
    if dev:
        nav.append({"Developers": dev})
    return nav


def on_config(config, **kwargs):
    generate_references()
    generate_tutorial()
    config["nav"] = navigation()
    return config
