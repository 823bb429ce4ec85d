"""What every kernel module shares: whether the kernels run, the numba decorator, the batch
size below which NumPy runs, and the check that the NumPy a kernel fuses is unchanged."""

from __future__ import annotations

import importlib.util
import os

#: The kernels may run: numba is installed and ``GI_PATHTRACER_KERNELS`` is not ``0``. (numba is
#: imported only when they are loaded, `kernels.warm_up`: a command that fails on its input, or
#: a small render, does not pay its 0.35 s.)
WANTED = os.environ.get("GI_PATHTRACER_KERNELS", "1") != "0" and importlib.util.find_spec("numba") is not None


def _njit(fn):
    import numba  # the kernel modules are imported by `warm_up` only

    # error_model="numpy": a float division by zero gives inf or nan, as in NumPy, not an exception
    return numba.njit(nogil=True, cache=True, error_model="numpy")(fn)


def originals(*places: tuple[object, str]) -> dict:
    """``{(owner, name): the attribute}`` of the NumPy functions a kernel fuses, taken when their
    module is imported, for `unchanged`."""
    return {(owner, name): getattr(owner, name) for owner, name in places}


def unchanged(fused: dict, *instances: object) -> bool:
    """Whether every NumPy function a kernel fuses is still the one it was written against: for a
    class, as the type of the matching one of `instances` sees it (a gi-check variant overrides
    a term in a subclass), else the module's own attribute (a test that mutates a function to
    see the self-test fail replaces it there). Otherwise the NumPy runs, with the change."""
    types_ = [type(x) for x in instances]
    for (owner, name), fn in fused.items():
        if isinstance(owner, type):
            seen = [t for t in types_ if issubclass(t, owner)]
            if any(getattr(t, name) is not fn for t in seen) or getattr(owner, name) is not fn:
                return False
        elif getattr(owner, name) is not fn:
            return False
    return True


#: Below this many rows a call runs the NumPy expressions: a kernel gains nothing there, and
#: NumPy's matrix products of one or two rows take other BLAS paths (other roundings).
MIN_ROWS = 64
