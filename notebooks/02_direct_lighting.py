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
# # Direct lighting: uniform hemisphere vs light sampling
#
# `estimate_direct_lighting_hemisphere` (`-H`) shoots uniform directions and counts the emission they hit;
# `estimate_direct_lighting_importance` samples points on the lights. Same expectation (in `--physical`
# mode), very different noise.

# %%
import numpy as np

from gi_pathtracer.teaching import course_renderer, course_scene, show

scene = course_scene()  # scenes/cbox_spheres.dae
W, H = 160, 120
render = course_renderer(scene, W, H)  # the course's 480 x 360 view, at a third of the resolution


# %%
ref = render(max_depth=1, spp=256, light_samples=4, mode="physical", seed=99).image  # reference
hem = render(max_depth=1, spp=16, light_samples=4, mode="physical", hemisphere=True).image
imp = render(max_depth=1, spp=16, light_samples=4, mode="physical").image


def rmse(a):
    return float(np.sqrt(np.mean((a - ref) ** 2)))


show(
    [hem, imp, ref],
    [f"hemisphere, RMSE {rmse(hem):.3f}", f"light sampling, RMSE {rmse(imp):.3f}", "reference"],
)
print(f"equal samples: hemisphere sampling has {rmse(hem) / rmse(imp):.1f}x the error of light sampling")
assert rmse(hem) > 1.3 * rmse(imp), "light sampling should be clearly less noisy at equal samples"

# %% [markdown]
# **Why the CS184 images differ.** In the course code the lamp is described twice: an *area light* that
# light sampling sees, and an emissive *quad* that rays (and `-H`) see. Its area-light pdf is also too small
# by the distance to the light, which brightens every light-sampled surface by that distance (about 1.5x on
# the floor). `--physical` makes it one lamp with the correct pdf.

# %%
cs_imp = render(max_depth=1, spp=64, light_samples=4).image
cs_hem = render(max_depth=1, spp=64, light_samples=4, hemisphere=True).image
show([cs_imp, cs_hem, imp], ["cs184: light sampling", "cs184: -H", "physical"])
floor = (slice(H - 22, H - 4), slice(W // 4, 3 * W // 4))
ratio = cs_imp[floor].mean() / ref[floor].mean()
print("floor brightness, cs184 light sampling / physical:", ratio)
assert 1.3 < ratio < 1.9, "the pdf quirk brightens the floor by about its distance to the lamp (~1.5x)"
