"""`python -m gi_pathtracer.check` runs `gi-check`."""

from .cli import main

raise SystemExit(main())
