"""Small helpers for notebooks and tests: per-path samples, the course view at small sizes,
mean and standard error, images for matplotlib."""

from __future__ import annotations

import numpy as np

from .camera import Camera
from .integrators import INTEGRATORS, make_context
from .modes import get_mode
from .output import cs184_tonemap
from .stats import mean_se  # noqa: F401  (the notebooks' mean and standard error)


def course_view(scene, width: int = 160, height: int = 120, course: tuple[int, int] = (480, 360)) -> Camera:
    """The CS184 view of a `course`-sized frame (default 480 x 360: the whole box) rendered at a
    smaller `width` x `height` (a plain ``-r 160 120`` would crop instead, as CS184 does)."""
    return Camera.course(scene, width, height, frame=course)


def path_samples(
    scene,
    n: int,
    seed: int,
    integrator: str = "wavefront",
    mode: str = "cs184",
    pixels: tuple[np.ndarray, np.ndarray] | None = None,
    resolution=(480, 360),
    **settings,
) -> np.ndarray:
    """Radiance (n, 3) of `n` independent camera paths through random pixels of a region.

    Each path picks a pixel of `pixels` (default: the whole CS184 frame of `resolution`) and a
    uniform point inside it, so the mean estimates the region's mean radiance; `settings` are
    `integrators.Context` fields (``max_depth``, ``light_samples``, ``rr``, ``mis``, ...).
    """
    w, h = resolution
    ctx = make_context(scene, get_mode(mode), seed=seed, **settings)
    cam = Camera.cs184(scene, w, h)
    ctx.znear, ctx.zfar = cam.znear, cam.zfar
    rng = np.random.default_rng(seed + 1000)
    if pixels is None:
        px, py = rng.integers(0, w, n), rng.integers(0, h, n)
    else:
        k = rng.integers(0, len(pixels[0]), n)
        px, py = pixels[0][k], pixels[1][k]
    o, d = cam.generate_rays(px, py, rng.uniform(size=(n, 2)).astype(np.float32))
    path_ids = np.arange(n, dtype=np.uint64) + np.uint64(seed) * np.uint64(1 << 40)
    return INTEGRATORS[integrator](ctx).Li(o, d, path_ids).astype(np.float64)


def display(img: np.ndarray) -> np.ndarray:
    """A linear image as CS184's PNG bytes would show it (for ``plt.imshow``)."""
    return cs184_tonemap(img)


def render_small(scene, spp: int = 16, size: tuple[int, int] = (160, 120), seed: int = 1, **settings):
    """Render the course's 480 x 360 view of `scene` at a small `size` (see `course_view`), with
    adaptive stopping off unless ``adaptive`` is given; `settings` are `RenderSettings` fields."""
    from .renderer import render

    settings.setdefault("adaptive", (spp, 0.0))
    w, h = size
    return render(scene, spp=spp, resolution=(w, h), camera=course_view(scene, w, h), seed=seed, **settings)


def show(images: list[np.ndarray], titles: list[str], size: float = 3.2) -> None:
    """Show linear images side by side as CS184's PNGs would look (matplotlib)."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(images), figsize=(size * len(images), size * 0.8))
    for ax, img, title in zip(np.atleast_1d(axes), images, titles, strict=True):
        ax.imshow(display(img))
        ax.set_title(title)
        ax.axis("off")
    plt.tight_layout()
    plt.show()


def course_scene(name: str = "cbox_spheres.dae"):
    """A scene of this repository's ``scenes/`` folder, found from the working directory upward
    (notebooks run from ``notebooks/`` or the repository root)."""
    import pathlib

    from .scene import load_scene

    here = pathlib.Path.cwd()
    root = next((p for p in [here, *here.parents] if (p / "scenes").is_dir()), None)
    if root is None:
        raise FileNotFoundError(f"no scenes/ folder above {here}: run from a clone of the repository")
    return load_scene(root / "scenes" / name)


def course_renderer(scene, width: int = 160, height: int = 120):
    """``render(s=scene, spp=16, **settings)``: `render_small` at width x height, with `scene` as
    the default scene (the notebooks' one-line renders)."""

    def render(s=scene, spp: int = 16, **settings):
        return render_small(s, spp=spp, size=(width, height), **settings)

    return render
