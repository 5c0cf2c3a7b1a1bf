"""Help-page details of the command line, shared by every command and group.

Typer labels every option with its type in the help panels, flags included (``--quiet
<bool>``, as if the flag took a value). The command and group classes here drop the label of
flags (the ``--help`` flag too, which click adds to each command). The root group also lists
its commands in the order a user works with them (:data:`ORDER`) instead of the order of
registration.
"""

from __future__ import annotations

from typer.core import TyperCommand, TyperGroup

#: ``flexitube --help`` lists the commands in this order (others, if any, after them): a case
#: is run, linearised, checked; results are drawn and exported; then the tools that take no
#: case file.
ORDER = ("run", "modes", "critical", "check", "demo", "sweep", "plot", "animate", "view", "vtk",
         "stability", "waves")


def _untyped_flags(params: list) -> list:
    for param in params:
        if getattr(param, "is_flag", False):
            param.metavar = ""  # shown instead of the type; a flag takes no value
    return params


class Command(TyperCommand):
    """A command whose help shows no type for its flags."""

    def get_params(self, ctx):
        return _untyped_flags(super().get_params(ctx))


class Group(TyperGroup):
    """A group whose help shows no type for its flags."""

    def get_params(self, ctx):
        return _untyped_flags(super().get_params(ctx))


class RootGroup(Group):
    """The ``flexitube`` group: commands listed in :data:`ORDER`."""

    def list_commands(self, ctx):
        names = list(self.commands)
        return [n for n in ORDER if n in names] + [n for n in names if n not in ORDER]
