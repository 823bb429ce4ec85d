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
# # One estimator, two forms
#
# `integrators/recursive.py` follows the lecture: one ray at a time, recursion for bounces.
# `integrators/wavefront.py` runs the same steps for a whole batch of paths, with throughput arrays and
# Russian-roulette masks. Both draw every random number from the same (path, bounce, purpose) stream, so
# with one seed they trace the very same paths.

# %%
import inspect
import time

import matplotlib.pyplot as plt
import numpy as np

from gi_pathtracer.teaching import course_renderer, course_scene, path_samples

scene = course_scene()  # scenes/cbox_spheres.dae
W, H = 160, 120
render = course_renderer(scene, W, H)  # the course's 480 x 360 view, at a third of the resolution


# %%
from gi_pathtracer.integrators.recursive import RecursiveIntegrator
from gi_pathtracer.integrators.wavefront import WavefrontIntegrator

print(inspect.getsource(RecursiveIntegrator.at_least_one_bounce_radiance))

# %% [markdown]
# The wavefront's `at_least_one_bounce_step` is the recursion's body for all live paths at once: the same
# sections (`# -- emitter sampling`, `# -- BSDF sampling`, `# -- Russian roulette`, `# -- next
# intersection`) in the same order. Where the recursion returns `L_out + weight * L_next / p_continue`,
# the wavefront keeps each path's `throughput` and adds the light found at each vertex times it.
# Both call the same terms of the estimator (`integrators/terms.py`: `one_bounce_radiance`,
# `sample_bsdf`, `russian_roulette`, `emission_on_arrival`, ...), the recursion with batches of one.

# %%
print(inspect.getsource(WavefrontIntegrator.at_least_one_bounce_step))

# %% [markdown]
# **Same paths, same numbers; very different speed.**

# %%
n = 300
t = time.perf_counter()
rec = path_samples(scene, n, seed=5, integrator="recursive", max_depth=5)
t_rec = time.perf_counter() - t
t = time.perf_counter()
wav = path_samples(scene, n, seed=5, max_depth=5)
t_wav = time.perf_counter() - t
print("largest difference per path:", np.abs(rec - wav).max())
big = 60000
t = time.perf_counter()
path_samples(scene, big, seed=6, max_depth=5)
t_big = time.perf_counter() - t
rate_rec, rate_wav = n / t_rec, big / t_big
print(
    f"recursive: {rate_rec:,.0f} paths/s    wavefront: {rate_wav:,.0f} paths/s ({rate_wav / rate_rec:.0f}x)"
)

# %% [markdown]
# **Convergence.** Monte Carlo error falls as 1/sqrt(samples): with independent samples
# (`sampler="independent"`, the course renderer's kind) the RMSE against a reference has slope -1/2
# on a log-log plot. The default sampler, Owen-scrambled Sobol' points, stratifies each pixel's
# samples in every dimension it uses: the same expectation (the image is unbiased), but an error
# that falls faster, here with a slope near -2/3 and at each spp about a third of the RMSE.

# %%
ref = render(max_depth=3, spp=1024, light_samples=2, seed=100).image
spps = [2, 4, 8, 16, 32, 64]
slopes = {}
for sampler in ("independent", "sobol"):
    err = [
        np.sqrt(
            np.mean((render(max_depth=3, spp=s, light_samples=2, seed=s, sampler=sampler).image - ref) ** 2)
        )
        for s in spps
    ]
    slopes[sampler] = np.polyfit(np.log(spps), np.log(err), 1)[0]
    plt.loglog(spps, err, "o-", label=f"{sampler}: slope {slopes[sampler]:.2f}")
    if sampler == "independent":
        plt.loglog(spps, err[0] * (np.array(spps) / spps[0]) ** -0.5, "--", label="slope -1/2")
plt.xlabel("samples per pixel")
plt.ylabel("RMSE")
plt.legend()
plt.show()
assert -0.65 < slopes["independent"] < -0.35
assert slopes["sobol"] < slopes["independent"] - 0.08  # stratified: faster than 1/sqrt(spp)
