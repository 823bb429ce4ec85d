"""The fast tier (``-m "not slow"``) is well defined: every name `support.slow` marks is a real
test, and every test file keeps quick tests in the fast tier (so it still reaches every module)."""

from __future__ import annotations

import ast
from pathlib import Path

from support.slow import SLOW

TESTS = Path(__file__).resolve().parent


def functions_of(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    return {n.name for n in tree.body if isinstance(n, ast.FunctionDef) and n.name.startswith("test_")}


def test_every_slow_entry_names_a_test():
    for file, name in SLOW:
        path = TESTS / file
        assert path.is_file(), file
        if name != "*":
            assert name.split("[")[0] in functions_of(path), (file, name)


def test_every_test_file_keeps_quick_tests():
    whole = {f for f, t in SLOW if t == "*"}
    for path in sorted(TESTS.glob("test_*.py")):
        if path.name in whole or path.name == "test_benchmarks.py":  # bench: slow by its marker
            continue
        slow = {t for f, t in SLOW if f == path.name and "[" not in t}
        assert functions_of(path) - slow, f"{path.name}: every test is slow"
