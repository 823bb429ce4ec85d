"""``python -m gi_pathtracer.selftest [-k PATTERN] [--list]``: exit 0 when every check passes."""

from __future__ import annotations

import argparse
import sys

from . import CHECKS, run


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m gi_pathtracer.selftest", description=__doc__)
    p.add_argument(
        "-k", default="", metavar="PATTERN", help="run only checks whose name or row contains this"
    )
    p.add_argument("--list", action="store_true", help="list the checks and what each compares against")
    a = p.parse_args(argv)
    if a.list:
        for c in CHECKS:
            print(f"{c.name}: {c.row} [{c.modes}] vs {c.truth}")
        return 0
    return 0 if run(a.k) else 1


if __name__ == "__main__":
    sys.exit(main())
