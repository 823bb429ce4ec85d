"""Bridges to other renderers (Mitsuba 3) for cross-checks and benchmarks."""
