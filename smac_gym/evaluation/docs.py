"""The results tables of ``README.md`` and ``docs/``, embedded from their run folders.

A table in a Markdown file is written between two markers that name the
``summary.md`` it copies (a path from the repository's top)::

    <!-- table: docs/evaluation/summary.md -->
    | policy | terrain | ... |
    <!-- end table -->

``python -m smac_gym.evaluation.docs`` rewrites every such block from its
file; ``--check`` changes nothing and exits with status 1 if any block differs
from its file (``tests/evaluation/test_docs_tables.py`` runs the check).
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import time
from importlib.metadata import version
from pathlib import Path
from typing import Any

#: The repository's top (this file is smac_gym/evaluation/docs.py).
ROOT = Path(__file__).resolve().parents[2]
BLOCK = re.compile(r"(<!-- table: (?P<source>\S+) -->\n)(?P<body>.*?)(<!-- end table -->)",
                   re.DOTALL)


def run_record(command: list[str], started: float,
               packages: tuple[str, ...] = ("smac_gym", "pybullet", "numpy")) -> dict[str, Any]:
    """The ``run.json`` of a run folder: its command line, wall time (s since ``started``,
    a `time.perf_counter` reading), the packages' versions and the machine."""
    return {
        "command": command,
        "wall_time_s": round(time.perf_counter() - started, 1),
        "versions": {name: version(name) for name in packages},
        "python": platform.python_version(),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores",
    }


def documents(root: Path = ROOT) -> list[Path]:
    """The Markdown files whose tables are embedded: the README and ``docs/*.md``."""
    return [root / "README.md", *sorted((root / "docs").glob("*.md"))]


def embed(text: str, root: Path = ROOT) -> str:
    """``text`` with every table block replaced by the file it names."""
    def table(match: re.Match[str]) -> str:
        source = root / match["source"]
        if not source.is_file():
            raise FileNotFoundError(f"table source {match['source']} does not exist")
        return match[1] + source.read_text().rstrip("\n") + "\n" + match[4]
    return BLOCK.sub(table, text)


def stale(root: Path = ROOT) -> list[str]:
    """The documents (relative paths) with a table block that differs from its file."""
    return [str(path.relative_to(root)) for path in documents(root)
            if path.is_file() and embed(path.read_text(), root) != path.read_text()]


def main(argv: list[str] | None = None) -> int:
    """Embed the tables (or with ``--check`` only report stale ones); the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--check", action="store_true",
                        help="change nothing; exit 1 if a table differs from its summary.md")
    args = parser.parse_args(argv)
    outdated = stale()
    if args.check:
        for name in outdated:
            print(f"{name}: a table differs from its summary.md "
                  "(python -m smac_gym.evaluation.docs rewrites it)")
        return 1 if outdated else 0
    for name in outdated:
        path = ROOT / name
        partial = path.with_name(f".{path.name}.partial")  # whole or not at all: renamed in
        try:
            partial.write_text(embed(path.read_text()))
            partial.replace(path)
        finally:
            partial.unlink(missing_ok=True)
        print(f"rewrote the tables of {name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
