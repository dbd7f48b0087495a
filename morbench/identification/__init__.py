"""The identification bench: cases (experiments), Monte Carlo runs of identifier plugins,
the Cramer-Rao bound of each experiment, tables and figures.

Entry points: :func:`morbench.identification.cases.get` / ``load`` (the case format is in that
module's docstring), :func:`morbench.identification.runner.run_case` (one case, every
identifier and level, a pandas table).
"""
