"""Markdown tables of an identification Monte Carlo (:func:`~.runner.run_case`).

Two views of one table: the *reproduction* (our mean and variance, with Monte Carlo standard
errors, beside the printed ones, and how many standard errors apart they are) and the
*efficiency* (bias, variance, MSE over the Cramer-Rao bound with its standard error, coverage
of the method's own 95 % intervals, SER of the identified model, failures).  Run times vary
from run to run, so they are never in these tables: :func:`split_timings` moves them to a
table of their own (``results/ident_timings.csv``), and the same command gives byte-identical
tables.
"""

from __future__ import annotations

import math

import pandas as pd

from morbench.report.markdown import markdown_table

__all__ = ["FORMATS", "TIMING_COLUMNS", "efficiency_table", "four_digits", "reproduction_table",
           "split_timings", "to_markdown"]

#: Columns of the timings table (:func:`split_timings`).
TIMING_COLUMNS = ["case", "identifier", "settings", "level", "runs", "ms_per_fit"]


def reproduction_table(df: pd.DataFrame) -> pd.DataFrame:
    """Rows with a printed counterpart: ours (mean, se, var, se) beside the printed values;
    ``z_mean = (ours - printed) / se`` and ``var_ratio = ours / printed``."""
    d = df[df["printed_table"].astype(str) != ""].copy()
    d["z_mean"] = (d["mean"] - d["printed_mean"]) / d["mean_se"]
    d["var_ratio"] = d["var"] / d["printed_var"]
    d["z_var"] = (d["var"] - d["printed_var"]) / d["var_se"]
    return d[["identifier", "printed_table", "level", "param", "true", "mean", "mean_se",
              "printed_mean", "z_mean", "var", "var_se", "printed_var", "var_ratio", "z_var",
              "runs"]]


def efficiency_table(df: pd.DataFrame) -> pd.DataFrame:
    """Every identifier, level and parameter: bias, variance, MSE/CRLB and the rest, and the
    commonest reason of its failed runs (no timings: they are in :func:`split_timings`' second
    table)."""
    return df[["identifier", "settings", "level", "param", "bias", "var", "crlb",
               "mse_over_crlb", "mse_over_crlb_se", "coverage95", "ser_db_median", "runs",
               "failed", "converged", "failure"]]


def split_timings(df: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``(table, timings)``: the results without the per-fit time (the same for every run of
    the same command) and one timing row per case, identifier, settings and level."""
    table = df.drop(columns=["ms_per_fit"], errors="ignore")
    if "ms_per_fit" not in df.columns:
        return table, pd.DataFrame(columns=TIMING_COLUMNS)
    timings = df.drop_duplicates(["case", "identifier", "settings", "level"])[TIMING_COLUMNS]
    return table, timings.reset_index(drop=True)


def four_digits(v: float) -> str:
    """At most four significant digits and three decimals (``1.678``, ``12.41``, ``164.6``,
    ``4.897e+04``): a ratio such as MSE/CRLB is printed to the digits an iterative
    identifier's estimates settle to (their stopping rules leave 1e-8 to 1e-6 of the
    parameters to the rounding of the machine), not to fixed decimals of a large number."""
    a = abs(v)
    if a >= 1e4:
        return format(v, ".4g")
    decimals = 3 if a == 0 else int(min(3, max(0, 3 - math.floor(math.log10(a)))))
    return format(v, f".{decimals}f")


FORMATS = {
    "mean": ".4f", "mean_se": ".4f", "printed_mean": ".4f", "z_mean": ".1f", "var": ".4g",
    "var_se": ".2g", "printed_var": ".4g", "var_ratio": ".2f", "z_var": ".1f", "bias": ".4f",
    "crlb": ".4g", "mse_over_crlb": four_digits, "mse_over_crlb_se": four_digits,
    "mse_over_oe": ".3f", "mse_over_oe_se": ".3f", "first_order_over_crlb": ".3f",
    "mse_over_crlb_cv": ".3f",
    "mse_over_crlb_cv_se": ".3f", "target": ".2f", "coverage95": ".3f",
    "ser_db_median": ".2f", "converged": ".3f", "ms_per_fit": ".1f", "true": "g", "level": "g",
}


def to_markdown(df: pd.DataFrame) -> str:
    """``df`` as Markdown with this module's number formats."""
    return markdown_table(df, FORMATS)
