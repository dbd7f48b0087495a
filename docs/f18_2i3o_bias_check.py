"""Evidence for docs/f18.md (the 2I3O bias of Table 5.3): Algorithm 7 on 2I4O and 2I3O at NNSR
100 % (20 seeded runs), converged (joint inner solve) against the printed scheme truncated
(alternating inner steps, 22, 5 and 1 iterations).  Run: ``.venv/bin/python
docs/f18_2i3o_bias_check.py`` (about a minute); prints the bias and standard deviation of the
denominator [a3, a2, a1, a0]."""

import numpy as np

from morbench.core.mft.constrained import constrained_awls
from morbench.identification.f18.case import load_case

SCHEMES = (("joint converged", dict(max_iter=50, tol=1e-7)),
           ("alternate, 22 it", dict(inner="alternate", max_iter=22, tol=1e-300)),
           ("alternate, 5 it", dict(inner="alternate", max_iter=5, tol=1e-300)),
           ("start only (1 it)", dict(inner="alternate", max_iter=1, tol=1e-300)))


def main(runs: int = 20) -> None:
    case = load_case("f18-lateral")
    df = case.data()
    t = df.t.to_numpy()
    U = df[case.inputs].to_numpy()
    true = case.published_den()[1:]
    for outs in (["beta", "p", "r", "phi"], ["beta", "p", "r"]):
        Y0 = df[outs].to_numpy()
        sig = case.unit_sigma(outs)
        for label, kw in SCHEMES:
            ds = []
            for r in range(runs):
                rng = np.random.default_rng([5304, 1, r])
                Y = Y0 + rng.standard_normal(Y0.shape) * sig
                ds.append(constrained_awls(t, U, Y, 4, M=10, nu=1.0, num_degree=3,
                                           **kw).den[1:])
            ds = np.array(ds)
            print(f"{len(outs)} outputs, {label}: bias {np.round(ds.mean(0) - true, 3)} "
                  f"std {np.round(ds.std(0, ddof=1), 3)}", flush=True)


if __name__ == "__main__":
    main()
