"""Checks on the files a command is asked to write, made before any work is done."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from .errors import MorbenchError

__all__ = ["check_output_path"]


def check_output_path(
    path: str | Path,
    *,
    inputs: Iterable[str | Path | None] = (),
    overwrite: bool = True,
    option: str = "--out",
) -> Path:
    """Refuse an output path that would destroy an input, is a folder, or has no folder.

    ``overwrite=False`` also refuses an existing file (the caller offers ``--force``).
    """
    p = Path(path)
    if p.is_dir():
        raise MorbenchError(f"{option} {p} is a folder; give a file name inside it")
    if not p.parent.exists():
        raise MorbenchError(f"{option} {p}: the folder {p.parent} does not exist; create it first")
    target = p.resolve()
    for i in inputs:
        if i is not None and Path(str(i)).exists() and Path(str(i)).resolve() == target:
            raise MorbenchError(
                f"{option} {p} is one of this command's inputs; write to another file"
            )
    if not overwrite and p.exists():
        raise MorbenchError(f"{option} {p} exists; choose another name or pass --force")
    return p
