"""Old import path of the variable-projection engine: now :mod:`morbench.core.outputerror`.

The names below are the engine's (:mod:`morbench.core.outputerror.varpro` and
:mod:`morbench.core.outputerror.stable`), imported back for code that used this module.
"""

from morbench.core.outputerror.stable import den_from_params, params_from_poles, random_params
from morbench.core.outputerror.varpro import VarPro, solve_varpro

__all__ = ["VarPro", "den_from_params", "params_from_poles", "random_params", "solve_varpro"]
