"""Output paths checked before any work starts.

Every command that writes a file or a directory checks it first, so that a run or a long
computation never ends in a traceback because its output cannot be written: an existing
directory where a file is wanted (or the reverse), a read-only folder, a wrong suffix. A
missing parent folder is created. The errors are :class:`~flexitube.errors.ParameterError`
naming the option or key that chose the path (one line, exit code 2 on the command line).
"""

from __future__ import annotations

import os
from pathlib import Path

from flexitube.errors import ParameterError


def writable_directory(directory, name: str) -> Path:
    """``directory``, created if needed (with its parents) and checked writable by writing
    and removing a probe file. ``name``: the option or key that chose it, for the error."""
    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        raise ParameterError(name, "is an existing file; give a directory", str(directory))
    try:
        directory.mkdir(parents=True, exist_ok=True)
        probe = directory / ".flexitube-write-test"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise ParameterError(name, f"cannot be written ({exc.strerror or exc})",
                             str(directory)) from None
    return directory


def writable_file(path, name: str, suffixes: tuple[str, ...] = ()) -> Path:
    """``path`` of a file to (over)write: its suffix one of ``suffixes`` (lower case, with
    the dot; any if empty), not an existing directory, its folder created if needed and
    writable, and the file itself writable if it exists."""
    path = Path(path)
    if suffixes and path.suffix.lower() not in suffixes:
        raise ParameterError(name, "must be a file name ending in " + " or ".join(suffixes),
                             str(path))
    if path.is_dir():
        raise ParameterError(name, "is an existing directory; give a file name", str(path))
    writable_directory(path.parent, name)
    if path.exists() and not os.access(path, os.W_OK):
        raise ParameterError(name, "cannot be written (permission denied)", str(path))
    return path
