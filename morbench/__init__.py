"""morbench: benchmark suite and modelling workbench for reduced-order models.

Plain functions on python-control systems::

    import morbench
    h2 = morbench.cases.get("H2")
    red = morbench.reduce(h2.plant, 3, "bt-matchdc")
    morbench.ser_f(h2.plant, red, h2.band("low"))     # dB, Shen eq. 3.2
    morbench.ser_t(h2.plant, red, h2.horizon)         # dB, Shen eq. 3.1
"""

from morbench.core import plants, score
from morbench.core.bands import Band, parse_band
from morbench.core.errors import MorbenchError, MorbenchWarning
from morbench.core.record import Record
from morbench.core.score import dc_gain_error, hankel_bound, hinf_error, score_model, ser_f, ser_t
from morbench.diagnosis import Model, compare, diagnose, load_csv, model_from_spec
from morbench.identification.fit import fit
from morbench.reduction import cases
from morbench.reduction.api import reduce

__version__ = "0.1.0"

__all__ = [
    "Band",
    "Model",
    "compare",
    "diagnose",
    "load_csv",
    "model_from_spec",
    "MorbenchError",
    "MorbenchWarning",
    "Record",
    "cases",
    "dc_gain_error",
    "fit",
    "hankel_bound",
    "hinf_error",
    "parse_band",
    "plants",
    "reduce",
    "score",
    "score_model",
    "ser_f",
    "ser_t",
]
