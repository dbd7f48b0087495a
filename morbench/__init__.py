"""morbench: benchmark suite and modelling workbench for reduced-order models.

Plain functions on python-control systems::

    import morbench
    h2 = morbench.cases.get("H2")
    red = morbench.reduce(h2.plant, 3, "bt-matchdc")
    morbench.ser_f(h2.plant, red, h2.band("low"))     # dB, Shen eq. 3.2
    morbench.ser_t(h2.plant, red, h2.horizon)         # dB, Shen eq. 3.1
"""

from . import cases, plants, score
from .api import reduce
from .bands import Band, parse_band
from .diagnosis import Model, compare, diagnose, load_csv, model_from_spec
from .errors import MorbenchError, MorbenchWarning
from .fit import fit
from .record import Record
from .score import dc_gain_error, hankel_bound, hinf_error, score_model, ser_f, ser_t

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
