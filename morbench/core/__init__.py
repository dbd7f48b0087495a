"""The core every bench and plugin uses: systems, plants, bands, signals, scores, balanced
numerics, the output-error engine, the MFT numerics, validation, errors, I/O, threads,
progress, executors and the plugin contract."""
