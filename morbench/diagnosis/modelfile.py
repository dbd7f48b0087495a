"""Model files: what ``fit --save`` writes, and the outputs of other commands read as ``--model``.

Three JSON shapes reach :func:`morbench.diagnosis.model.load_model` from a file or inline text:

* a **model spec**, ``{"num": [...], "den": [...], "effects": [...], "name": ..., "note": ...}``
  — what ``diagnose --save`` and ``fit --save`` write (the latter with ``name``/``note`` saying
  how the model was fitted, so ``score`` and older readers take the file unchanged);
* the **JSON output of** ``morbench fit --json``: a report whose ``"model"`` key holds the spec,
  with the fit's own numbers (``method``, ``order``, ``params``, SERs ...) beside it; reports of
  versions before that key carry ``num``/``den`` at the top level among the report's keys;
* the **JSON output of** ``morbench diagnose --json``: a report with the model after ``--add``
  under ``"model"`` (already unwrapped by :func:`morbench.reduction.modelspec.resolve_model`).

:func:`model_spec` turns any of them into the spec :func:`model_from_spec` reads, so that
``fit -> compare -> diagnose -> --add -> compare`` runs with no hand edits.  :func:`saved_model`
builds the file ``fit --save`` writes.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from morbench.core.errors import MorbenchError

__all__ = ["FIT_REPORT_KEYS", "model_spec", "saved_model"]

#: keys only a ``morbench fit --json`` report has (any two of them mark one)
FIT_REPORT_KEYS = ("method", "order", "params", "iterations", "converged", "ser_db",
                   "intersample", "stable", "data")


def _is_fit_report(spec: Mapping[str, Any]) -> bool:
    return sum(k in spec for k in FIT_REPORT_KEYS) >= 2


def model_spec(spec: Any) -> Any:
    """The model spec inside a parsed ``--model`` JSON value (see the module docstring).

    A plain spec is returned as it is (its keys are checked later, so a typo is still refused);
    a ``fit --json`` report gives its ``"model"`` (or, for older reports, its ``num``/``den``);
    anything else is returned unchanged for the spec checks to refuse with their message.
    Nothing the caller passed is modified.
    """
    if not isinstance(spec, Mapping) or not _is_fit_report(spec):
        return spec
    if "outputs" in spec and "model" not in spec:
        raise MorbenchError("this fit report holds a model with several outputs "
                            f"({', '.join(map(str, spec['outputs']))}); compare and diagnose "
                            "take a SISO model: fit one output, or give its num/den")
    inner = spec.get("model")
    if isinstance(inner, Mapping):
        return dict(inner)
    return {k: spec[k] for k in ("num", "den") if k in spec}


def saved_model(report: Mapping[str, Any]) -> dict[str, Any]:
    """The JSON object ``fit --save`` writes for a SISO ``fit`` report.

    A plain model spec (``num``, ``den``) with ``name`` and ``note`` saying how it was made and
    both SERs, named — readable as ``--model`` by ``compare``, ``diagnose`` and ``score``.
    """
    sers = (f"SER {report['ser_from_rest_db']:.2f} dB simulated from rest, "
            + ("n/a" if report.get("ser_free_x0_db") is None
               else f"{report['ser_free_x0_db']:.2f} dB")
            + " with a free initial state (as compare computes it)")
    return {
        "name": f"{report['method']} order {report['order']}",
        "note": (f"morbench fit {report['data']} --order {report['order']} --method "
                 f"{report['method']}: {sers}"),
        "num": list(report["num"]),
        "den": list(report["den"]),
    }
