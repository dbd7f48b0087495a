"""The F-18 identification study (Shen 1993, ch. 5): cases, Monte Carlo, tables, figures."""
