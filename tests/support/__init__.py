"""Helpers the tests share (not tests themselves): paths, statistics, scene builders, the
chi-square test, COLLADA writers and the golden renders. Fixtures live in ``conftest.py``."""
