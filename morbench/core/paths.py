"""The files a command writes (checks made before any work is done, and atomic writes), and
where the shared data live.

:func:`check_output_path` refuses an output before the work; :func:`atomic_output` and
:func:`atomic_write_text` write through a temporary file renamed into place, so that a failure
(``/dev/full``, a folder removed meanwhile, an error of the writer) leaves nothing half-written
and becomes one :class:`~morbench.core.errors.MorbenchError` line.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterable, Iterator
from contextlib import contextmanager, suppress
from pathlib import Path

from morbench.core.errors import MorbenchError

__all__ = ["DATA_ENV", "DATA_SUFFIXES", "atomic_output", "atomic_write_text", "check_model_path",
           "check_output_path", "shared_data_dir"]

#: Names of data files: a JSON model written under one of them would pass for a record.
DATA_SUFFIXES = (".csv", ".tsv", ".txt", ".dat", ".mat", ".npy", ".npz", ".parquet", ".xlsx")

#: the environment variable that points to another copy of the shared data folder
DATA_ENV = "MORBENCH_SHARED_DATA"


def shared_data_dir() -> Path:
    """The shared data folder: ``$MORBENCH_SHARED_DATA``, else ``../shared/data`` beside the
    repository (the data are never part of the project; a caller checks that what it needs
    exists and names both places when it does not)."""
    env = os.environ.get(DATA_ENV)
    if env:
        return Path(env)
    package = next(p for p in Path(__file__).resolve().parents if p.name == "morbench")
    return package.parent.parent / "shared" / "data"  # wherever this module sits in it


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


def check_model_path(path: str | Path, option: str = "--save") -> Path:
    """Refuse a model file (JSON) named like a data file (``x.csv``): the next command that
    reads it as data would fail on JSON, and a record could be overwritten by a model."""
    p = Path(path)
    if p.suffix.lower() in DATA_SUFFIXES:
        raise MorbenchError(f"{option} {p}: the model is written as JSON, not as "
                            f"{p.suffix.lower()[1:].upper()}; name it {p.with_suffix('.json')}")
    return p


@contextmanager
def atomic_output(path: str | Path, *, option: str = "--out") -> Iterator[Path]:
    """Yield a temporary file beside ``path``; on success it replaces ``path`` in one rename.

    Nothing half-written is ever left under the asked name: when the writer fails (a full disk,
    a vanished folder, an exception of its own) the temporary file is removed and ``path`` is
    as it was.  A path that exists and is not a regular file (``/dev/null``, ``/dev/full``, a
    pipe) is written directly: renaming over a device would replace it.  A file-system failure
    becomes a :class:`MorbenchError` naming ``option``, the path and the system's reason; other
    exceptions pass through unchanged.  The new file gets the mode of the file it replaces, or
    the usual 0666 less the umask.
    """
    p = Path(path)
    tmp: Path | None = None
    try:
        if p.exists() and not p.is_file():
            yield p
            return
        fd, name = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".part", dir=p.parent or ".")
        os.close(fd)
        tmp = Path(name)
        yield tmp
        os.chmod(tmp, p.stat().st_mode & 0o7777 if p.exists() else 0o666 & ~_umask())
        os.replace(tmp, p)
        tmp = None
    except OSError as e:
        raise MorbenchError(f"{option} {p}: cannot write it ({_reason(e)}); choose another "
                            "file or folder") from None
    finally:
        if tmp is not None:
            with suppress(OSError):
                tmp.unlink()


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _reason(e: OSError) -> str:
    return e.strerror or str(e) or type(e).__name__


def atomic_write_text(path: str | Path, text: str, *, option: str = "--out") -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically (see :func:`atomic_output`)."""
    with atomic_output(path, option=option) as tmp:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
    return Path(path)
