"""One grey-box model for the diagnosis: a linear part with effects at declared places.

:mod:`.linear` (the linear part, any order, with its mass), :mod:`.effect` (the effect
protocol), :mod:`.inputs`, :mod:`.forces`, :mod:`.outputs` (the effects), :mod:`.model` (the
nonlinear LFR form) and :mod:`.simulate` (one simulator; its compiled sweeps in
:mod:`.compiled` and :mod:`.compiled_events`).  ``docs/greybox.md`` describes them.
"""

from .effect import PLACES, Effect
from .forces import BoucWen, CoulombFriction, CubicSpring, QuadraticSpring
from .inputs import ActuatorLag, InputBias, Saturation
from .linear import LinearPart
from .model import LFR, GreyBox
from .outputs import OutputOffset, SensorLag
from .simulate import simulate, simulate_states

__all__ = ["LFR", "PLACES", "ActuatorLag", "BoucWen", "CoulombFriction", "CubicSpring",
           "Effect", "GreyBox", "InputBias", "LinearPart", "OutputOffset", "QuadraticSpring",
           "Saturation", "SensorLag", "simulate", "simulate_states"]
