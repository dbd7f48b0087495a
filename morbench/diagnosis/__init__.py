"""Diagnosis: compare a model with measurements, find the missing physical effect, add it.

::

    from morbench.diagnosis import compare, diagnose, load_csv
    data = load_csv("cases/demos/f18_actuator.csv")
    cmp = compare(data, {"num": [-1.5358, -0.2435], "den": [1, 0.5095, 0.3579]})
    d = diagnose(data, "cases/demos/f18_actuator.model.json", add=["lag"])
    d["candidates"][0]["kind"], d["after"]["ser_db"], d["model"]
"""

from .compare import CompareResult, compare
from .data import Data, from_arrays, load_csv
from .diagnose import Diagnosis, demo_names, diagnose, load_demo
from .effects import CATALOGUE, Effect, effect_from_spec
from .model import Model, load_model, model_from_spec
from .oefit import FitResult, fit

__all__ = [
    "CATALOGUE",
    "CompareResult",
    "Data",
    "Diagnosis",
    "Effect",
    "FitResult",
    "Model",
    "compare",
    "demo_names",
    "diagnose",
    "effect_from_spec",
    "fit",
    "from_arrays",
    "load_csv",
    "load_demo",
    "load_model",
    "model_from_spec",
]
