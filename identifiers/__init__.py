"""Identifier plugins (package ``morbench_identifiers``): one module per method, each a thin
plugin over the core (:mod:`morbench.identifiers` is the contract)."""
