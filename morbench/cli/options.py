"""The options the command families share.

``-o KEY=VALUE`` pairs, whole numbers >= 1, and the executor options (``--workers N | --dask
ADDRESS``, ``--quiet``).  Imports nothing of the command line back, so every ``morbench.cli``
module can use it.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from morbench.core.errors import MorbenchError

__all__ = ["executor_options", "parse_options", "positive_int"]


def parse_options(pairs: list[str] | None) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for p in pairs or []:
        if "=" not in p:
            raise MorbenchError(f"option '{p}' must be KEY=VALUE")
        k, v = p.split("=", 1)
        if not k.strip():
            raise MorbenchError(f"option '{p}' has no name; write KEY=VALUE")
        if k.strip() in out:
            raise MorbenchError(f"option {k.strip()} is given twice (-o {p}); give each "
                                "option once")
        try:
            out[k.strip()] = json.loads(v)
        except json.JSONDecodeError:
            out[k.strip()] = v
    return out


def positive_int(option: str) -> Any:
    """An argparse ``type``: a whole number >= 1, the message naming ``option``."""
    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{option} takes a whole number, got '{text}'") from None
        if n < 1:
            raise argparse.ArgumentTypeError(f"{option} must be at least 1, got {n}")
        return n

    return parse


def _workers(text: str) -> int | None:
    """``--workers``: a whole number from 1 to the cores this process may use (more processes
    than cores only add memory; the check comes before any process starts)."""
    from morbench.core.limits import available_cores

    n = positive_int("--workers")(text)
    cores = available_cores()
    if n > cores:
        raise argparse.ArgumentTypeError(
            f"--workers {n} is more than the {cores} core(s) this process may use; give at "
            f"most {cores}, or leave it out")
    return n


def executor_options(p: argparse.ArgumentParser, default_workers: int | None) -> None:
    ex = p.add_mutually_exclusive_group()
    ex.add_argument("--workers", type=_workers, default=default_workers, metavar="N",
                    help="processes (default: " + ("one per core" if default_workers is None
                                                    else str(default_workers)) + ")")
    ex.add_argument("--dask", default=None, metavar="ADDRESS",
                    help="a dask.distributed scheduler address, or 'local' for a LocalCluster")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
