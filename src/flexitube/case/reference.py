"""The case-file reference, generated from the schema (``docs/reference/case-file.md``).

Every key of :mod:`flexitube.case.schema` with its type, unit, default, allowed values and
meaning, one table per section, so the documentation can never disagree with the validation.
"""

from __future__ import annotations

import inspect
import math
import typing

import annotated_types

from flexitube.case.schema import SECTIONS, CaseModel, PointLoad, Section

_UNIT_TEXT = {"1": "–", "": ""}


def _type_text(info) -> str:
    extra = info.json_schema_extra or {}
    if "type_text" in extra:
        return extra["type_text"]
    ann = info.annotation
    args = [a for a in typing.get_args(ann) if a is not type(None)]
    if typing.get_origin(ann) is typing.Literal:
        return "string"
    if args and typing.get_origin(ann) is not typing.Literal:
        ann = args[0]
        while typing.get_origin(ann) is typing.Annotated:
            ann = typing.get_args(ann)[0]
    if typing.get_origin(ann) is typing.Literal:
        return "string"
    return {float: "number", int: "integer", str: "string", bool: "boolean"}.get(ann, "list")


def _allowed(info) -> str:
    extra = info.json_schema_extra or {}
    if "allowed_text" in extra:
        return extra["allowed_text"]
    ann = info.annotation
    if typing.get_origin(ann) is typing.Literal:
        return " \\| ".join(f'`"{v}"`' for v in typing.get_args(ann))
    parts = []
    for m in info.metadata:
        for attr, sym in (("gt", ">"), ("ge", "≥"), ("lt", "<"), ("le", "≤")):
            if isinstance(m, getattr(annotated_types, attr.capitalize())):
                parts.append(f"{sym} {getattr(m, attr):g}")
    return ", ".join(parts)


def _default(info) -> str:
    d = info.default
    if d is None:
        return "—"
    if isinstance(d, bool):
        return f"`{str(d).lower()}`"
    if isinstance(d, str):
        return f'`"{d}"`'
    if isinstance(d, float) and math.isinf(d):
        return "`inf`"
    if isinstance(d, tuple | list):
        return "`[" + ", ".join(f"{x:g}" if isinstance(x, float) else repr(x) for x in d) + "]`"
    if isinstance(d, Section):
        return ""
    return f"`{d:g}`" if isinstance(d, float) else f"`{d}`"


def _escape(text: str) -> str:
    return " ".join(text.split()).replace("|", "\\|")


def section_table(model: type[Section]) -> str:
    """Markdown table of one section's keys."""
    rows = ["| key | type | unit | default | allowed | meaning |", "|---|---|---|---|---|---|"]
    for name, info in model.model_fields.items():
        unit = (info.json_schema_extra or {}).get("unit", "")
        rows.append(
            f"| `{name}` | {_type_text(info)} | {_UNIT_TEXT.get(unit, unit)} | "
            f"{_default(info)} | {_allowed(info)} | {_escape(info.description or '')} |"
        )
    return "\n".join(rows)


def markdown() -> str:
    """The whole case-file reference page (Markdown)."""
    out = [
        "# Case-file reference",
        "",
        "<!-- generated from flexitube.case.schema by docs/hooks.py; do not edit -->",
        "",
        "A case file is TOML in SI units. Every table and every key is optional: a missing key "
        "takes its default. Unknown keys, wrong types, out-of-range values and inconsistent "
        "combinations are errors, reported on one line that names the key, e.g.",
        "",
        "```text",
        "flexitube: error: tube.inner_radius: must be < tube.outer_radius (0.011 m), got 0.012",
        "flexitube: error: fluid.sped: unknown key; did you mean 'speed'?",
        "```",
        "",
        "Check a file without running it: `flexitube check CASE.toml` "
        "(`--resolved` prints every key with its value).",
        "",
        "Top-level keys:",
        "",
    ]
    top = {k: v for k, v in CaseModel.model_fields.items() if k not in SECTIONS}
    out.append("| key | type | default | meaning |")
    out.append("|---|---|---|---|")
    for name, info in top.items():
        out.append(f"| `{name}` | {_type_text(info)} | {_default(info)} | "
                   f"{_escape(info.description or '')} |")
    for name, model in SECTIONS.items():
        doc = inspect.cleandoc(model.__doc__ or "")
        first, _, rest = doc.partition("\n\n")
        title = first.split(":", 1)[1].strip() if ":" in first else first
        title = title[:1].upper() + title[1:]
        out += ["", f"## `[{name}]`", "", title]
        if rest:
            out += ["", " ".join(rest.split())]
        out += ["", section_table(model)]
        if name == "loads":
            pdoc = inspect.cleandoc(PointLoad.__doc__ or "")
            pfirst, _, prest = pdoc.partition("\n\n")
            out += ["", "### `[[loads.point]]`", "",
                    pfirst.split(":", 1)[1].strip().capitalize() + " "
                    + " ".join(prest.split()), "",
                    section_table(PointLoad)]
    return "\n".join(out) + "\n"
