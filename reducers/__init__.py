"""morbench's built-in reducers, one module per method (installed as ``morbench_reducers``).

Each is registered under the entry-point group ``morbench.reducers`` in ``pyproject.toml``.
"""
