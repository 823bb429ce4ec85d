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
# # Russian roulette
#
# After each bounce a path continues with probability p and, if it does, is divided by p. The estimate stays
# unbiased for any p; p trades time against noise. CS184 also *forces* the first bounce (the camera ray's
# hit always continues when m > 1).

# %%
import time

import matplotlib.pyplot as plt
import numpy as np

from gi_pathtracer.teaching import course_renderer, course_scene, mean_se, path_samples

scene = course_scene()  # scenes/cbox_spheres.dae
W, H = 160, 120
render = course_renderer(scene, W, H)  # the course's 480 x 360 view, at a third of the resolution


# %%
ps = [0.2, 0.35, 0.5, 0.7, 0.85, 1.0]
means, ses, variances, times = [], [], [], []
for i, p in enumerate(ps):
    t = time.perf_counter()
    x = path_samples(scene, 20000, seed=i, max_depth=12, rr=p).mean(axis=1)
    times.append(time.perf_counter() - t)
    m, s = mean_se(x)
    means.append(m)
    ses.append(s)
    variances.append(x.var())
fig, ax = plt.subplots(1, 3, figsize=(12, 3.2))
ax[0].errorbar(ps, means, yerr=np.array(ses) * 2, fmt="o")
ax[0].set_title("mean +- 2 SE: unbiased")
ax[1].plot(ps, variances, "o-")
ax[1].set_title("variance per path")
ax[2].plot(ps, times, "o-")
ax[2].set_title("seconds for 20000 paths")
for a in ax:
    a.set_xlabel("continuation probability")
plt.tight_layout()
plt.show()
z = (np.array(means) - means[-1]) / np.hypot(ses, ses[-1])
print("z vs p = 1:", np.round(z, 2))
assert np.all(np.abs(z) < 4)

# %% [markdown]
# **Efficiency** is 1 / (variance x time): the best p balances the two.

# %%
eff = 1 / (np.array(variances) * np.array(times))
plt.plot(ps, eff / eff.max(), "o-")
plt.xlabel("continuation probability")
plt.ylabel("relative efficiency")
plt.show()

# %% [markdown]
# **The forced first bounce.** Without it a low p often stops at the camera ray's hit, so the first indirect
# bounce -- most of the indirect light -- is carried by few, heavily weighted paths. Look at the light of
# exactly two bounces (`-m 2 -o 0`): same mean, much more variance.

# %%
s = dict(max_depth=2, accumulate=False, rr=0.3)
on = path_samples(scene, 40000, seed=40, **s).mean(axis=1)
off = path_samples(scene, 40000, seed=41, forced_first_bounce=False, **s).mean(axis=1)
for name, x in (("forced", on), ("not forced", off)):
    m, se = mean_se(x)
    print(f"{name:11s} mean {m:.4f} +- {se:.4f}   variance {x.var():.5f}")
print(f"variance without / with the forced bounce: {off.var() / on.var():.1f}x")
