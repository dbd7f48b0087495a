"""Print the accuracy table of docs/greybox.md: the grey-box simulator against solve_ivp.

Run from the repository root: ``.venv/bin/python docs/greybox_accuracy.py`` (a few minutes).
It uses the cases and the solve_ivp reference of ``tests/diagnosis/test_lfr_simulate.py``;
with ``places``, those of ``tests/diagnosis/test_lfr_places.py`` (the delay, series mode,
dead band, Hammerstein map, play, Wiener map, square-root outflow and level caps; about a
minute).
"""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "diagnosis"))

import test_lfr_simulate as T  # noqa: E402

from morbench.diagnosis.lfr import simulate  # noqa: E402


def places() -> None:
    import test_lfr_places as P

    print("| case | effects | ZOH 50 | ZOH 8 | ZOH 5 | FOH 50 | FOH 8 | FOH 5 |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for name in sorted(P.CASES):
        row = [f"{P.error(name, hold, spp)[0]:.1e}" for hold in ("zoh", "foh")
               for spp in (50, 8, 5)]
        kinds = ", ".join(e.kind for e in P.CASES[name][0]().effects)
        print(f"| {name} | {kinds} | " + " | ".join(row) + " |", flush=True)
    row = []
    for hold in ("zoh", "foh"):
        for spp in (50, 8, 5):
            u, dt = P.record(spp, True, seed=5)
            u = 1.6 * u
            b, k1, k2 = P.TANK["b"], P.TANK["k1"], P.TANK["k2"]
            model = P.GreyBox(P.LinearPart.stores(b, [0.0, 0.0]), [
                P.SqrtOutflow(k=k1, state=0, into=1), P.SqrtOutflow(k=k2, state=1),
                P.LevelCap(level=P.CAPS["level1"], share=P.CAPS["share"], state=0, into=1),
                P.LevelCap(level=P.CAPS["level2"], state=1)])
            got = simulate(model, u, dt, hold, x0=[(b / k1) ** 2, (b / k2) ** 2])
            want = P.reference_caps(u, dt, hold, **P.CAPS)
            row.append(f"{np.max(np.abs(got - want)) / np.max(np.abs(want)):.1e}")
    print("| cascade_caps | sqrt_outflow x2, level_cap x2 | " + " | ".join(row) + " |")


def main() -> None:
    if sys.argv[1:] == ["places"]:
        places()
        return
    print("| case | effects | ZOH 50 | ZOH 8 | ZOH 5 | FOH 50 | FOH 8 | FOH 5 |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for name in sorted(T.CASES):
        ph = T.CASES[name]
        row = []
        for hold in ("zoh", "foh"):
            for spp in (50, 8, 5):
                u, dt = T.record(spp)
                got = simulate(T.model_of(ph), u, dt, hold)
                ref = T.reference(ph, u, dt, hold)
                row.append(f"{np.max(np.abs(got - ref)) / np.max(np.abs(ref)):.1e}")
        kinds = ", ".join(e.kind for e in T.model_of(ph).effects)
        print(f"| {name} | {kinds} | " + " | ".join(row) + " |", flush=True)


if __name__ == "__main__":
    main()
