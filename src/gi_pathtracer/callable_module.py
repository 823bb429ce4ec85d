"""Packages that are also functions: ``gp.check(...)`` and ``gp.figures(...)``.

The package ``gi_pathtracer.check`` and its function `check` share a name, and importing the
package binds the name to the module; so the module is made callable instead of shadowed."""

from __future__ import annotations

import sys
import types
from collections.abc import Callable


def make_callable(module_name: str, function: Callable) -> None:
    """Make the (imported) module `module_name` call `function` when called."""

    class CallableModule(types.ModuleType):
        def __call__(self, *args, **kwargs):
            return function(*args, **kwargs)

    CallableModule.__doc__ = f"The module {module_name}, callable as {function.__name__}."
    sys.modules[module_name].__class__ = CallableModule
