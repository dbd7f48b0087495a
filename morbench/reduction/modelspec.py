"""Resolve the text of a ``--model`` option into a model spec or a published system.

One loader for every command that takes ``--model`` (``score``, ``compare``, ``diagnose``).  The
accepted forms are

* inline JSON, ``{"num": [...], "den": [...]}`` (or any other spec
  :func:`morbench.core.systems.system_from_spec` reads, e.g. ``{"A": ..., "B": ..., ...}``);
* the path of a JSON file holding such a spec (a file whose top level has a ``"model"`` key but
  no ``num``/``A``, such as the JSON output of ``morbench diagnose``, is read from that key);
* ``CASE:published:NAME[:printed]`` — a published model of a case (``:printed``: the digits
  exactly as printed);
* ``published:NAME[:printed]`` — the same for the command's default case (``score --case``).

The loader only finds and parses the model; what a command accepts in a spec (effects, say) is
checked by the command.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import control as ct

from morbench.core.errors import MorbenchError

__all__ = ["FORMS", "ModelSource", "resolve_model"]

#: the accepted forms, as error messages name them
FORMS = "inline JSON, an existing JSON file, or CASE:published:NAME[:printed]"


@dataclass(frozen=True)
class ModelSource:
    """Where a ``--model`` came from and what it holds.

    Exactly one of ``spec`` (parsed JSON, not yet validated) and ``system`` (a published model)
    is set.
    """

    label: str
    spec: Mapping[str, Any] | None = None
    system: ct.LTI | None = None
    eq: str = ""
    path: Path | None = None


def _unwrap(spec: Any) -> Any:
    if isinstance(spec, Mapping) and "model" in spec and "num" not in spec and "A" not in spec:
        return spec["model"]
    return spec


def _published(text: str, case: Any, qualifiers: list[str]) -> ModelSource:
    name = qualifiers[0] if qualifiers else ""
    if len(qualifiers) > 2 or (len(qualifiers) == 2 and qualifiers[1] != "printed"):
        raise MorbenchError(
            f"'{text}': the only qualifier is ':printed'; write published:NAME or "
            "published:NAME:printed"
        )
    m = case.model(name)
    printed = len(qualifiers) == 2
    return ModelSource(label=text, system=m.printed_system if printed else m.system, eq=m.eq)


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """A JSON object, refusing a key given twice (``json`` keeps the last without a word)."""
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise MorbenchError(f"--model: key '{k}' is given twice in one object; give each "
                                "key once")
        out[k] = v
    return out


def resolve_model(text: str, default_case: str | Any | None = None) -> ModelSource:
    """Find the model a ``--model`` text names.

    Parameters
    ----------
    text : str
        Inline JSON, a JSON file path, ``CASE:published:NAME[:printed]`` or
        ``published:NAME[:printed]``.
    default_case : str or Case, optional
        The case ``published:NAME`` refers to (``score --case``).  Without it that form is
        refused with a message naming ``CASE:published:NAME``.

    Returns
    -------
    ModelSource
        The label, and the parsed spec (JSON forms) or the system (published forms).

    Raises
    ------
    MorbenchError
        One-line message naming what is wrong and how to fix it.
    """
    from morbench.reduction import cases

    if not isinstance(text, str) or not text.strip():
        raise MorbenchError(f"give a model: {FORMS}")
    s = text.strip()
    if s.startswith("{"):
        try:
            spec = json.loads(s, object_pairs_hook=_unique_keys)
        except json.JSONDecodeError as e:
            raise MorbenchError(f"--model is not valid JSON: {e.msg} at position {e.pos}") from None
        return ModelSource(label="inline", spec=_unwrap(spec))
    parts = s.split(":")
    if parts[0] == "published":
        if default_case is None:
            raise MorbenchError(f"--model '{s}' names no case; write CASE:{s} (e.g. H2:{s})")
        case = cases.get(default_case) if isinstance(default_case, str) else default_case
        return _published(s, case, parts[1:])
    path = Path(s)
    if path.is_file():
        try:
            spec = json.loads(path.read_text(encoding="utf-8"), object_pairs_hook=_unique_keys)
        except json.JSONDecodeError as e:
            raise MorbenchError(
                f"model file {path} is not valid JSON: {e.msg} (line {e.lineno})"
            ) from None
        except UnicodeDecodeError:
            raise MorbenchError(
                f"model file {path} is not a text JSON file; give a UTF-8 JSON spec"
            ) from None
        return ModelSource(label=str(path), spec=_unwrap(spec), path=path)
    if len(parts) >= 3 and parts[1] == "published":
        return _published(s, cases.get(parts[0]), parts[2:])
    if path.is_dir():
        raise MorbenchError(f"--model '{s}' is a folder; give a JSON file inside it")
    forms = "published:NAME or CASE:published:NAME" if default_case is not None \
        else "CASE:published:NAME"
    raise MorbenchError(
        f"--model '{s}' is neither inline JSON, an existing JSON file, nor {forms}; "
        "check the file path or use one of these forms"
    )
