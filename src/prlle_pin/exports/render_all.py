"""Render the URDF of every published set and preset in every kind: ``urdf/{set}_{kind}.urdf``.

Run ``python -m prlle_pin.exports.render_all [--out DIR]`` from a checkout to regenerate the
repository's ``urdf/`` folder (the default), or give any folder.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path

from ..anthropometry import PRESETS
from ..parameters import PUBLISHED_SETS, parameter_set
from ..urdf import KINDS, build_urdf, write_atomic, xacro_dir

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
            warnings.simplefilter("ignore")  # the published sets' repairs are in their notes
            params = parameter_set(name)
        for kind in KINDS:
            paths.append(write_atomic(Path(out) / urdf_name(name, kind), build_urdf(params, kind)))
    return paths


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: ``--out DIR`` (default: the checkout's ``urdf/``)."""
    parser = argparse.ArgumentParser(prog="python -m prlle_pin.exports.render_all")
    parser.add_argument("--out", default=None, help="folder (default: the checkout's urdf/)")
    args = parser.parse_args(argv)
    if args.out is None and xacro_dir().parent.name != "urdf":
        parser.error("--out is required outside a checkout (no urdf/ folder beside src/)")
    out = Path(args.out) if args.out else xacro_dir().parent
    paths = render_all(out)
    print(f"wrote {len(paths)} URDFs to {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
