# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.8
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # A gallery of common mistakes, and `gi-check` on each
#
# Each entry of `gi_pathtracer.check.mistakes.CATALOGUE` is a small variant of the course estimator
# (one overridden term of `EstimatorTerms`, the terms both walks share) that makes a mistake students
# make somewhere in the assignment -- ray generation (Part 1), intersection (Part 2), direct lighting
# and the BSDF (Part 3), global illumination (Part 4), the pixel's average (Part 5). Here
# each is rendered on the course Cornell box beside the correct image, and `gp.check` -- the Python
# side of the `gi-check` command -- is asked about it: is the image right, where is it wrong, and which
# mistake does it look like?
#
# The student images use another seed and another Russian-roulette constant than the check's
# reference: `gi-check` compares *expectations*, not noise.

# %%
import matplotlib.pyplot as plt
import numpy as np

import gi_pathtracer as gp
from gi_pathtracer.check import CATALOGUE
from gi_pathtracer.check.mistakes import applicable, render_mistake
from gi_pathtracer.teaching import course_scene, course_view, display

scene = course_scene("CBspheres_lambertian.dae")  # the course's Cornell box, as scenes/ ships it
W, H = 160, 120
view = course_view(scene, W, H)  # the course's 480 x 360 view (lamp included) at 160 x 120
settings = dict(spp=64, light_samples=2, max_depth=3, resolution=(W, H))


def student(mistake=None, seed=5, **extra):
    """A student's render: their own seed and roulette constant (0.7), the course's flags and
    the course renderer's independent samples; with `mistake`, the image a student making it
    gets (`render_mistake`)."""
    kw = dict(camera=view, seed=seed, rr=0.7, sampler="independent", **{**settings, **extra})
    return render_mistake(scene, mistake, **kw) if mistake else gp.render(scene, **kw).image


correct = student()
result = gp.check(correct, scene, camera=view, **settings)
print(result.summary())

# %% [markdown]
# The correct image passes: every block's mean residual (student minus reference) is within the
# noise both images carry. Now each mistake that changes this image. The z-map shows where: red blocks
# are brighter than the reference, blue darker.

# %%
elsewhere = {"shadow-ray-reaches-light"}  # shown below, on the lamp as the course's files hold it
shown = [
    m
    for m in applicable(gp.RenderSettings(**settings).validate(), len(scene.lights))
    if m.name not in elsewhere
]


def show(m) -> None:
    """One entry: the correct image, the mistake's, the z of blocks and gi-check's answer."""
    img = student(m)
    res = gp.check(img, scene, camera=view, **settings)
    fig, ax = plt.subplots(1, 3, figsize=(11, 2.9))
    ax[0].imshow(display(correct))
    ax[0].set_title("correct")
    ax[1].imshow(display(img))
    ax[1].set_title(m.name)
    lim = 3 * res.comparison.z_threshold
    ax[2].imshow(np.clip(np.nan_to_num(res.zmap), -lim, lim), cmap="RdBu_r", vmin=-lim, vmax=lim)
    ax[2].set_title("z of blocks")
    for a in ax:
        a.axis("off")
    plt.tight_layout()
    plt.show()
    print(f"{m.name}: {m.description}")
    print("gi-check:", res.summary(), "\n")


# %%
# in two cells, each well inside the notebook tests' time limit per cell
for m in shown[: len(shown) // 2]:
    show(m)

# %%
for m in shown[len(shown) // 2 :]:
    show(m)

# %% [markdown]
# Four entries need other settings or another scene to show at all: the wrong hemisphere pdf only
# matters with `-H`, `-o 0` returning the accumulated sum only with `-o 0`, dividing by the
# number of lights only where there are two (here the lamp twice, each at its own power), and shadow
# rays that end exactly on the light sample only where the lamp's own quad crosses the light's plane.
# In the course's files it does, by a hair: their Blender transform tilts it 5e-8 across the plane in
# double precision, so it blocks the samples on part of the lamp. In `scenes/` the quad lies 1e-8
# above the plane, and a student making that slip gets the right image there; `as_course_file` tilts
# it as the course's files do.

# %%
from gi_pathtracer.check.lamp import as_course_file

two_lamps = scene.replace(lights=list(scene.lights) * 2)
for name, extra, sc in (
    ("hemisphere-pdf", dict(hemisphere=True), scene),
    ("o0-accumulates", dict(accumulate=False), scene),
    ("divided-by-light-count", {}, two_lamps),
    ("shadow-ray-reaches-light", {}, as_course_file(scene)),
):
    m = next(m for m in CATALOGUE if m.name == name)
    kw = dict(camera=view, seed=5, rr=0.7, sampler="independent", **{**settings, **extra})
    res = gp.check(render_mistake(sc, m, **kw), sc, camera=view, **{**settings, **extra})
    print(f"{name}: {m.description}\ngi-check:", res.summary(), "\n")

# %% [markdown]
# Two slips at once are named as both: here no cosine in direct lighting *and* no recursion. The
# joint fit renders the pair made at once (their overrides joined), because two slips interact: their
# changes do not simply add.

# %%
from gi_pathtracer.check import variants
from gi_pathtracer.integrators import on_walk

both = type("NoCosineDirectOnly", (variants.NoCosineDirect, variants.DirectOnly), {})
kw = dict(camera=view, seed=6, rr=0.7, sampler="independent", **settings)
res = gp.check(gp.render(scene, integrator=on_walk(both), **kw).image, scene, camera=view, **settings)
print(res.summary())

# %% [markdown]
# Every mistake runs on either walk: the recursion renders the very same paths (a small image here,
# since the recursion is slow), equal to the wavefront's up to float rounding.

# %%
m = next(m for m in CATALOGUE if m.name == "no-cosine-direct")
small = dict(camera="fit", resolution=(12, 9), spp=2, max_depth=3, seed=1)
wave, rec = (render_mistake(scene, m, walk=w, **small) for w in ("wavefront", "recursive"))
print("largest difference between the walks:", float(np.abs(wave - rec).max()))

# %% [markdown]
# How the ranking works: for every mistake the catalogue holds its expected change of each block (its
# variant's render minus the correct estimator's, with the same random numbers). The student's block
# residuals are fitted by that change at its own size (a few entries, such as the roulette constant,
# have a fitted size); the joint fit then names the smallest set (up to three, or a uniform scale) that
# leaves only noise. The single-mistake ranking of the last image:

# %%
for f in res.ranking[:5]:
    print(f"{f.mistake.name:28s} explains {f.explained:6.1%}  amplitude {f.amplitude:4.2f}  fits: {f.fits}")
