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
# # The rendering equation in three functions
#
# CS184's path tracer estimates the light reaching the camera as
#
# `est_radiance_global_illumination = zero_bounce_radiance + at_least_one_bounce_radiance`,
#
# where `at_least_one_bounce_radiance` adds `one_bounce_radiance` (direct light) at every vertex and
# recurses. Here are the three functions as `gi_pathtracer` writes them, then their images.

# %%
import inspect

import matplotlib.pyplot as plt
import numpy as np

from gi_pathtracer.teaching import course_renderer, course_scene, mean_se, path_samples, show

scene = course_scene()  # scenes/cbox_spheres.dae
W, H = 160, 120
render = course_renderer(scene, W, H)  # the course's 480 x 360 view, at a third of the resolution


# %%
from gi_pathtracer.integrators.recursive import RecursiveIntegrator

print(inspect.getsource(RecursiveIntegrator.est_radiance_global_illumination))
print(inspect.getsource(RecursiveIntegrator.zero_bounce_radiance))

# %% [markdown]
# **Zero, one and at-least-one bounce.** `-m 0` keeps only emission; `-m 1 -o 0` only the light of exactly
# one bounce (direct light); `-m 5` minus `-m 0` is everything that bounced at least once.

# %%
zero = render(max_depth=0, spp=4).image
one = render(max_depth=1, accumulate=False, spp=32, light_samples=2).image
full = render(max_depth=5, spp=32, light_samples=2).image
show(
    [zero, one, full - zero, full],
    ["zero bounce", "one bounce (direct)", "at least one bounce", "all (m = 5)"],
)

# %% [markdown]
# **Per-bounce decomposition.** With `-o 0`, `-m k` renders only the light of exactly k bounces. The images
# for k = 0..5 add up to the accumulated `-m 5` image: the sums agree within their measured standard errors.

# %%
parts = [render(max_depth=k, accumulate=False, spp=32, light_samples=2, seed=10 + k).image for k in range(6)]
show(parts[1:], [f"exactly {k} bounce" + ("s" if k > 1 else "") for k in range(1, 6)], size=2.6)
total = np.sum(parts, axis=0)
print("image mean of the sum of bounces:", total.mean(), " accumulated m = 5:", full.mean())

# %%
# The same check as a z-test on independent path samples (what tests/test_integrators.py does):
acc = path_samples(scene, 20000, seed=1, max_depth=5)
ks = [path_samples(scene, 20000, seed=2 + k, max_depth=k, accumulate=False) for k in range(6)]
m_acc, se_acc = mean_se(acc)
m_sum = sum(mean_se(x)[0] for x in ks)
se_sum = np.sqrt(sum(mean_se(x)[1] ** 2 for x in ks))
z = (m_acc - m_sum) / np.hypot(se_acc, se_sum)
print("z per channel:", np.round(z, 2))
assert np.all(np.abs(z) < 4)
share = np.array([mean_se(x)[0].mean() for x in ks])
share /= share.sum()
plt.bar(range(6), share)
plt.xlabel("bounces")
plt.ylabel("share of the image")
plt.show()
