"""Read the package's data tables (CSV files whose leading ``#`` lines name their source)."""

from __future__ import annotations

import csv
from functools import cache
from importlib import resources


def data_path(name: str):
    """Path-like handle to a file in ``prlle_pin/data``."""
    return resources.files("prlle_pin") / "data" / name


@cache
def read_table(name: str) -> tuple[dict[str, str], ...]:
    """The rows of a packaged CSV table as dictionaries of strings."""
    text = data_path(name).read_text(encoding="utf-8")
    lines = [line for line in text.splitlines() if line.strip() and not line.startswith("#")]
    return tuple(csv.DictReader(lines))
