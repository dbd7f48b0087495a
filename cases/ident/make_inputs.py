"""Write the input samples of the Denery and Passeri benchmark cases (cases/ident/*.csv).

Run from the repository root: ``python cases/ident/make_inputs.py`` (deterministic).
"""

from pathlib import Path

import numpy as np

from morbench.studies.denery_study import doublet

HERE = Path(__file__).resolve().parent


def main() -> None:
    t = np.arange(401) * 0.05  # 20 s at 0.05 s: two smoothed doublets (section 6.1.1)
    u = doublet(t, 2.0, 0.5) + doublet(t, 2.0, 10.5)
    np.savetxt(HERE / "c8_doublets.csv", u, header="u", comments="", fmt="%.12g")
    t = np.arange(81) * 0.05  # 4 s maneuver (section 6.1.4)
    np.savetxt(HERE / "c8_maneuver_doublet.csv", doublet(t, 0.05, 0.5), header="u",
               comments="", fmt="%.12g")
    rng = np.random.default_rng(1972)  # Passeri: white Gaussian inputs, variance 0.05 rad^2
    np.savetxt(HERE / "f105b_long_input.csv", rng.standard_normal(207) * np.sqrt(0.05),
               header="u", comments="", fmt="%.12g")
    np.savetxt(HERE / "f105b_lat_input.csv", rng.standard_normal((209, 2)) * np.sqrt(0.05),
               header="u1,u2", comments="", fmt="%.12g", delimiter=",")


if __name__ == "__main__":
    main()
