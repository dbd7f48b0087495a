"""Print the accuracy table of docs/greybox.md: the grey-box simulator against solve_ivp.

Run from the repository root: ``.venv/bin/python docs/greybox_accuracy.py`` (a few minutes).
It uses the cases and the solve_ivp reference of ``tests/diagnosis/test_lfr_simulate.py``.
"""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "diagnosis"))

import test_lfr_simulate as T  # noqa: E402

from morbench.diagnosis.lfr import simulate  # noqa: E402


def main() -> None:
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
