"""Where the robot models live.

The URDF files sit in ``urdf/`` at the top of the repository, outside the
package, so that there is one copy of the geometry.  They are found in this
order:

1. the directory named by the environment variable ``SMAC_GYM_URDF_DIR``;
2. ``urdf/`` beside the package (a source checkout or an editable install);
3. ``<sys.prefix>/share/smac_gym/urdf`` (where a non-editable ``pip install .``
   puts them, see ``[tool.setuptools.data-files]`` in ``pyproject.toml``).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterable
from pathlib import Path

ENV_VAR = "SMAC_GYM_URDF_DIR"


def candidate_urdf_dirs() -> list[Path]:
    """The directories searched for URDF models, in order of preference."""
    dirs = []
    if os.environ.get(ENV_VAR):
        dirs.append(Path(os.environ[ENV_VAR]))
    dirs.append(Path(__file__).resolve().parents[2] / "urdf")
    for prefix in dict.fromkeys((sys.prefix, sys.base_prefix)):
        dirs.append(Path(prefix) / "share" / "smac_gym" / "urdf")
    return dirs


def urdf_path(name: str, search: Iterable[Path] | None = None) -> Path:
    """Absolute path of the robot model ``name`` (with or without ``.urdf``).

    Raises:
        FileNotFoundError: listing every directory searched.
    """
    filename = name if name.endswith(".urdf") else f"{name}.urdf"
    searched = list(search) if search is not None else candidate_urdf_dirs()
    for directory in searched:
        path = directory / filename
        if path.is_file():
            return path
    raise FileNotFoundError(
        f"robot model {filename!r} not found; searched: " + ", ".join(str(d) for d in searched)
    )
