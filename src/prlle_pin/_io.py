"""Atomic writes: a file or a whole folder appears complete or not at all."""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

#: Mode of every file the package writes (``mkstemp`` alone would give 0600).
FILE_MODE = 0o644
#: Name of the manifest that lists the files a folder writer put in its folder.
MANIFEST = ".prlle-files.json"


def write_file(path: str | os.PathLike, content: str | bytes) -> Path:
    """Write ``content`` to a temporary file beside ``path``, then rename it into place.

    Args:
        path: Destination; its folder is created if needed.
        content: Text (written as UTF-8) or bytes.

    Returns:
        The path written.
    """
    return write_with(path, lambda handle: handle.write(content), binary=isinstance(content, bytes))


def write_with(
    path: str | os.PathLike, writer: Callable, *, binary: bool = False, newline: str | None = None
) -> Path:
    """Call ``writer(handle)`` on a temporary file beside ``path``, then rename it into place.

    Args:
        path: Destination; its folder is created if needed.
        writer: Writes the content to the open handle.
        binary: Open the handle in binary mode.
        newline: The text handle's ``newline`` (``""`` for the csv module).

    Returns:
        The path written.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        if binary:
            handle = os.fdopen(fd, "wb")
        else:
            handle = os.fdopen(fd, "w", encoding="utf-8", newline=newline)
        with handle:
            writer(handle)
        os.chmod(tmp, FILE_MODE)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target


def save_figure(fig, path: str | os.PathLike, dpi: int = 110) -> Path:
    """Save a matplotlib figure atomically as PNG and close it."""
    import matplotlib.pyplot as plt

    try:
        return write_with(
            path, lambda h: fig.savefig(h, format="png", dpi=dpi, bbox_inches="tight"), binary=True
        )
    finally:
        plt.close(fig)


def _manifest(folder: Path) -> list[str] | None:
    """The names a folder writer left in ``folder`` (None if it holds no manifest)."""
    path = folder / MANIFEST
    if not path.is_file():
        return None
    try:
        names = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return [str(n) for n in names] if isinstance(names, list) else None


@contextlib.contextmanager
def replace_folder(path: str | os.PathLike, *, owned: Callable[[Path], bool]) -> Iterator[Path]:
    """Build a folder's new content in a temporary folder, then swap it in whole.

    Yields a temporary folder beside ``path``; when the block ends without error, every entry
    the previous writer left in ``path`` (its manifest, or the entries ``owned`` accepts when
    it left none) is removed and the new entries are moved in, with a manifest naming them.
    Entries the package did not write stay where they are; an error or an interrupt removes
    the temporary folder and leaves ``path`` as it was.

    Args:
        path: The destination folder (created if needed).
        owned: Whether an entry of an old folder without manifest is the package's to remove.
    """
    target = Path(path)
    if target.exists() and not target.is_dir():
        raise NotADirectoryError(f"{target} exists and is not a folder")
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp"))
    try:
        yield tmp
        names = sorted(p.name for p in tmp.iterdir())
        (tmp / MANIFEST).write_text(json.dumps(names), encoding="utf-8")
        os.chmod(tmp, 0o755)
        old = _manifest(target) if target.is_dir() else []
        if old is None:
            old = [p.name for p in target.iterdir() if p.name != MANIFEST and owned(p)]
        foreign = (
            [p for p in target.iterdir() if p.name not in old and p.name != MANIFEST]
            if (target.is_dir())
            else []
        )
        trash = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}.", suffix=".old"))
        try:
            if not target.exists():
                os.replace(tmp, target)
            elif not foreign:  # the folder is all ours: swap it whole
                os.replace(target, trash / "previous")
                os.replace(tmp, target)
            else:  # keep what others put there; replace our entries
                for name in old:
                    entry = target / name
                    if entry.exists() or entry.is_symlink():
                        os.replace(entry, trash / name)
                for name in [*names, MANIFEST]:
                    os.replace(tmp / name, target / name)
        finally:
            shutil.rmtree(trash, ignore_errors=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


#: What a name that becomes a file or folder name may hold.
SAFE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._+-]{0,63}")


def safe_name(name: object, field: str) -> str:
    """``name`` if it is safe as one file or folder name, else a ParameterError naming ``field``.

    Safe: 1–64 characters of letters, digits, ``.``, ``_``, ``+`` and ``-``, starting with a
    letter or digit (so no path separators, no ``..``, no hidden or absolute paths).
    """
    from .errors import ParameterError

    if not isinstance(name, str) or not SAFE_NAME.fullmatch(name) or ".." in name:
        shown = name if not isinstance(name, str) or len(name) <= 40 else f"{name[:40]}…"
        raise ParameterError(
            field,
            shown,
            "1–64 letters, digits, '.', '_', '+' or '-', starting with a letter or digit "
            "(it becomes a folder name)",
        )
    return name
