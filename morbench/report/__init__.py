"""The results writers: per-case tables, figures, the HTML report and the benchmark table."""
