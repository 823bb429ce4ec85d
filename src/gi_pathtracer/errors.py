"""Exceptions and warnings raised for user mistakes (as opposed to bugs)."""

from __future__ import annotations


class SceneError(ValueError):
    """A scene file (or scene object) is unreadable, malformed or inconsistent.

    The message is one line and names the file and the problem, so the CLI can print it as is.
    """


class SceneWarning(UserWarning):
    """Something in a scene file was ignored or interpreted leniently (unknown element, ...)."""


class ArgumentTypeError(TypeError, ValueError):
    """A public function got an argument of the wrong type; the message names the parameter, what
    it got and what it wants. Also a `ValueError`, so that code catching bad input keeps working."""


def expect(value, types, name: str, wanted: str):
    """`value` if it is an instance of `types`; else an `ArgumentTypeError` naming parameter
    `name` (e.g. ``"render: scene"``), what it wants (`wanted`) and what it got."""
    if isinstance(value, types):
        return value
    got = "None" if value is None else f"a {type(value).__module__.split('.')[0]}.{type(value).__qualname__}"
    if type(value).__module__ == "builtins" and value is not None:
        got = f"{type(value).__name__} {value!r}"[:80]
    raise ArgumentTypeError(f"{name} must be {wanted}, got {got}")
