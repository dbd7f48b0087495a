"""``python -m morbench.cli``: the ``morbench`` command."""

from morbench.cli import main

raise SystemExit(main())
