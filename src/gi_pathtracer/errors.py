"""Exceptions and warnings raised for user mistakes (as opposed to bugs)."""

from __future__ import annotations


class SceneError(ValueError):
    """A scene file (or scene object) is unreadable, malformed or inconsistent.

    The message is one line and names the file and the problem, so the CLI can print it as is.
    """


class SceneWarning(UserWarning):
    """Something in a scene file was ignored or interpreted leniently (unknown element, ...)."""
