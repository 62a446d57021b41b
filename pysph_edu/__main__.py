"""``python -m pysph_edu`` is the ``pysph-edu`` command."""

from ._launch import main

raise SystemExit(main())
