"""Render the URDF of every published set and preset in every kind: ``urdf/{set}_{kind}.urdf``.

``prlle urdf --all [--out DIR]`` runs it: from a checkout it regenerates the repository's
``urdf/`` folder (the default), or writes into any folder.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

from ..._io import write_file
from ...errors import InertiaRepairWarning
from ..anthropometry import PRESETS
from ..parameters import PUBLISHED_SETS, parameter_set
from ..urdf import KINDS, build_urdf, xacro_dir


def default_folder() -> Path | None:
    """The checkout's ``urdf/`` folder, or None in an installed package."""
    folder = xacro_dir().parent
    return folder if folder.name == "urdf" else None


SETS = (*PUBLISHED_SETS, *PRESETS)


def urdf_name(set_name: str, kind: str) -> str:
    """File name of one rendered URDF, e.g. ``boy10_coupled.urdf``."""
    return f"{set_name}_{kind}.urdf"


def render_all(out: str | os.PathLike) -> list[Path]:
    """Write every set's URDF of every kind into ``out`` (each file atomically).

    Returns:
        The paths written, SETS × KINDS order.
    """
    paths = []
    for name in SETS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", InertiaRepairWarning)  # repairs are in the notes
            params = parameter_set(name)
        for kind in KINDS:
            paths.append(write_file(Path(out) / urdf_name(name, kind), build_urdf(params, kind)))
    return paths
