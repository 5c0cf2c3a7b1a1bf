"""Checkpoints of a run's time loop, so that ``flexitube run CASE --resume DIR`` continues it.

After every saved chunk the runner writes ``DIR/checkpoint.npz``: the complete state the
chunk loop carries into the next chunk (the engine's pytree flattened into arrays: the
tube's state, the work sums and the integrator's solver data, e.g. the chord Newton's
factorised matrix and the predictor's step history), the frame counters and run statistics,
and the SHA-256 of the resolved case. It is written to a temporary file that replaces the
old one (``os.replace``), so that a process killed at any instant leaves either the previous
checkpoint or the new one, never a part of one. Continuing from it gives the same results
as the run that was not interrupted, to the last bit on the same machine and build.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import zipfile
from pathlib import Path

import numpy as np

from flexitube.errors import ParameterError

CHECKPOINT_FILE = "checkpoint.npz"
#: layout of the file; a checkpoint of another layout is refused
FORMAT = 1


def case_hash(case) -> str:
    """SHA-256 (hex) of the resolved case (every key, defaults filled in, overrides
    applied), without ``output.directory``: where the results go does not change them."""
    data = case.to_dict()
    data.get("output", {}).pop("directory", None)
    text = json.dumps(data, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def write(path, *, leaves, meta: dict) -> None:
    """Write a checkpoint atomically: ``leaves`` (the loop's arrays, in pytree order) and
    ``meta`` (JSON-serialisable: counters, statistics, case hash) into ``path``, through a
    temporary file in the same directory, flushed to disk, then renamed over ``path``."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    arrays = {f"leaf_{i:05d}": np.asarray(x) for i, x in enumerate(leaves)}
    meta = {**meta, "format": FORMAT, "leaves": len(arrays)}
    try:
        with open(tmp, "wb") as f:
            np.savez(f, meta=np.asarray(json.dumps(meta)), **arrays)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def read(path) -> tuple[dict, list[np.ndarray]]:
    """(meta, leaves) of the checkpoint at ``path``; a missing, truncated or corrupt file is
    a one-line :class:`ParameterError` naming ``--resume``."""
    path = Path(path)
    try:
        data = path.read_bytes()
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            meta = json.loads(str(z["meta"][()]))
            if meta.get("format") != FORMAT:
                raise ValueError(f"checkpoint layout {meta.get('format')!r}, "
                                 f"this version reads {FORMAT}")
            leaves = [z[f"leaf_{i:05d}"] for i in range(int(meta["leaves"]))]
    except FileNotFoundError:
        raise ParameterError("--resume", "no checkpoint to continue from", str(path)) from None
    except (OSError, ValueError, KeyError, TypeError, EOFError, zipfile.BadZipFile) as exc:
        reason = " ".join(str(exc).split())[:160] or type(exc).__name__
        raise ParameterError("--resume", f"the checkpoint {path} is unreadable (truncated or "
                             f"corrupt: {reason}); run the case again without --resume"
                             ) from None
    return meta, leaves
