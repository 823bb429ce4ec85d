"""`python -m gi_pathtracer` runs `gi-render`."""

from .cli import main

raise SystemExit(main())
