"""The benchmark cases, one TOML file per case (loaded by :mod:`morbench.cases`)."""
