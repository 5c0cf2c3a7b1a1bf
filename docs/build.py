"""Build the documentation site from the repository in one command.

    python docs/build.py [--gallery] [--fast]

1. the case-file and results references (also done by docs/hooks.py at every mkdocs build);
2. the validation report, ``docs/generate_validation.py`` (when present);
3. with ``--gallery``: runs the examples and regenerates the gallery (minutes; ``--fast`` for
   a coarse preview) — otherwise the committed gallery pictures are used;
4. ``mkdocs build --strict`` into ``site/``.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="Build the flexitube documentation site.")
    parser.add_argument("--gallery", action="store_true", help="rerun the examples")
    parser.add_argument("--fast", action="store_true", help="coarse gallery preview")
    args = parser.parse_args(argv)
    py = sys.executable
    validation = ROOT / "docs" / "generate_validation.py"
    if validation.exists():
        subprocess.run([py, str(validation)], check=True, cwd=ROOT)
    if args.gallery:
        cmd = [py, str(ROOT / "docs" / "generate_gallery.py")] + (["--fast"] if args.fast else [])
        subprocess.run(cmd, check=True, cwd=ROOT)
    subprocess.run([py, "-m", "mkdocs", "build", "--strict"], check=True, cwd=ROOT)
    return 0


if __name__ == "__main__":
    sys.exit(main())
