"""The reduction bench: the cases, ``morbench.reduce``, the comparison grid, sweeps, the
evidence checks and the bridge to pyMOR."""
