"""python -m gi_pathtracer.figures: the gi-figures command."""

from .cli import main

raise SystemExit(main())
