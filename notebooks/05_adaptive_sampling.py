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
# # Adaptive sampling
#
# CS184 stops sampling a pixel when the 95 % confidence interval of its illuminance is within `TOL` of its
# mean (`1.96 sigma / sqrt(n) <= TOL mu`), checked every `B` samples (`-a B TOL`, default 32 0.05). The
# sample-rate image shows where the samples went: blue few, red all. Here with the course renderer's
# independent samples (`sampler="independent"`), the case the course's rule is written for.

# %%
import time

import matplotlib.pyplot as plt
import numpy as np

from gi_pathtracer.teaching import course_renderer, course_scene, display

scene = course_scene()  # scenes/cbox_spheres.dae
W, H = 160, 120
render = course_renderer(scene, W, H)  # the course's 480 x 360 view, at a third of the resolution


# %%
from gi_pathtracer.output import rate_image

ref = render(max_depth=3, spp=1024, light_samples=2, seed=7).image
t = time.perf_counter()
fixed = render(max_depth=3, spp=256, light_samples=2, seed=8, sampler="independent")
t_fixed = time.perf_counter() - t
t = time.perf_counter()
adapt = render(max_depth=3, spp=256, light_samples=2, seed=9, adaptive=(32, 0.05), sampler="independent")
t_adapt = time.perf_counter() - t


def rmse(a):
    return float(np.sqrt(np.mean((a - ref) ** 2)))


fig, ax = plt.subplots(1, 3, figsize=(11, 3))
ax[0].imshow(display(adapt.image))
ax[0].set_title("adaptive")
ax[1].imshow(rate_image(adapt.counts, 256))
ax[1].set_title("sample rate")
ax[2].hist(adapt.counts.ravel(), bins=8)
ax[2].set_title("samples per pixel")
for a in ax[:2]:
    a.axis("off")
plt.tight_layout()
plt.show()
print(f"fixed 256 spp: {t_fixed:.1f} s, RMSE {rmse(fixed.image):.4f}")
print(
    f"adaptive:      {t_adapt:.1f} s, RMSE {rmse(adapt.image):.4f}, {adapt.counts.mean():.0f} spp on average"
)
assert adapt.counts.min() < 256 and adapt.counts.max() == 256, "some pixels stop early, the noisy ones do not"
assert adapt.counts.mean() < 0.9 * 256, "adaptive sampling should save samples (measured: 20 %)"
assert rmse(adapt.image) < 2 * rmse(fixed.image), "... without losing much accuracy"

# %% [markdown]
# Flat, converged regions (the lamp, the black outside of the box, smooth walls) stop after the first batch;
# the noisy regions (penumbrae, the spheres' shadowed sides) get all the samples. The stopping rule looks at
# the samples it stops on, so it is very slightly biased; the image mean stays within its statistical error
# (tests/test_production.py bounds it; docs/statistics.md has the figures). With the default sampler
# (Owen-scrambled Sobol' points) a pixel's samples are not independent, so `sigma / sqrt(n)` is not their
# error: there the test uses 8 independently scrambled replicates per pixel and Student's t on their spread
# (`gi_pathtracer.replicates`). That error estimate is right, but replicates give up part of the
# stratification's gain per sample (benchmarks/replicates.py measures it), so a render that does not need
# to stop early is better rendered with `-a B 0`.
