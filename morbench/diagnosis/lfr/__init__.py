"""One grey-box model for the diagnosis: a linear part with effects at declared places.

:mod:`.linear` (the linear part, any order, with its mass), :mod:`.effect` (the effect
protocol), :mod:`.inputs`, :mod:`.forces`, :mod:`.outputs` (the effects), :mod:`.model` (the
nonlinear LFR form) and :mod:`.simulate` (one simulator; its compiled sweeps in
:mod:`.compiled` and :mod:`.compiled_events`).  ``docs/greybox.md`` describes them.
"""

from .effect import PLACES, Effect
from .forces import (
    BoucWen,
    CoulombFriction,
    CubicSpring,
    LevelCap,
    QuadraticSpring,
    SqrtOutflow,
)
from .inputs import (
    ActuatorLag,
    Backlash,
    Deadzone,
    Delay,
    Hammerstein,
    InputBias,
    Saturation,
    SeriesMode,
)
from .linear import LinearPart
from .model import LFR, GreyBox
from .outputs import OutputOffset, SensorLag, Wiener, WienerMap
from .simulate import simulate, simulate_states

__all__ = ["LFR", "PLACES", "ActuatorLag", "Backlash", "BoucWen", "CoulombFriction",
           "CubicSpring", "Deadzone", "Delay", "Effect", "GreyBox", "Hammerstein", "InputBias",
           "LevelCap", "LinearPart", "OutputOffset", "QuadraticSpring", "Saturation", "SensorLag",
           "SeriesMode", "SqrtOutflow", "Wiener", "WienerMap", "simulate", "simulate_states"]
