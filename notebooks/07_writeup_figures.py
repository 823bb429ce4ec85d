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
# # The write-up figures, and what each series shows
#
# `gi-figures` (here `gp.figures`) renders every figure the CS184 3-1 write-up asks for, for Parts 3-5,
# each image with the `pathtracer` command it corresponds to, plus an `index.html` page. This notebook
# builds the **draft** set for CBbunny (160 x 120, spp capped at 16: about 20 s on 2 cores) and reads
# each series. `--quality preview` (240 x 180, up to 64 spp) and `--quality course` (the write-up's own
# counts at 480 x 360) are the same set with more samples.

# %%
import json
import pathlib
import tempfile

import matplotlib.pyplot as plt
import numpy as np

import gi_pathtracer as gp
from gi_pathtracer.output import cs184_tonemap, read_image

ROOT = pathlib.Path.cwd().resolve()
ROOT = ROOT.parent if ROOT.name == "notebooks" else ROOT
course = ROOT.parent / "shared" / "scenes" / "cs184" / "CBbunny.dae"  # present in the course checkout and CI
scene = course if course.exists() else ROOT / "scenes" / "CBspheres_lambertian.dae"
out = pathlib.Path(tempfile.mkdtemp(prefix="figures-"))

# %% [markdown]
# First a single render, watched as it refines: `display=True` shows the image after each round of
# samples (8, 16, 32, 64 spp) with a progress bar; interrupting the kernel keeps the samples taken.

# %%
# camera="course": the course's 480 x 360 view at 160 x 120 (CS184's -r would crop its centre)
settings = dict(spp=64, max_depth=3, resolution=(160, 120), adaptive=(8, 0.05), camera="course")
live = gp.render(gp.load_scene(scene), **settings, display=True)
print(live)

# %% [markdown]
# Now the whole draft set:

# %%
figs = gp.figures(str(scene), out, quality="draft", estimate=print)
print(figs)


# %%
def show(series: str, cols: int = 6, title: str | None = None):
    """The images of one series side by side, captioned with their labels."""
    chosen = [f for f in figs.figures if f.series == series]
    fig, axes = plt.subplots(1, len(chosen), figsize=(2.4 * len(chosen), 2.2), squeeze=False)
    for ax, f in zip(axes[0], chosen, strict=True):
        ax.imshow(cs184_tonemap(read_image(out / f"{f.key}.exr")[..., :3]))
        ax.set_title(f.label, fontsize=8)
        ax.axis("off")
    fig.suptitle(title or series)
    plt.show()
    return [figs.records[f.key]["command"] for f in chosen]


# %% [markdown]
# ## Part 3: direct light, two ways
#
# Both estimate the same integral of incoming light over the hemisphere. Uniform hemisphere sampling
# picks directions blindly and only rarely hits the small area light: grainy. Light sampling picks points
# on the light itself and divides by that pdf: much less noise for the same samples.

# %%
show("direct")

# %% [markdown]
# At 1 sample per pixel, more light rays per shading point only average the shadow test over the lamp:
# the penumbra's noise falls as the number of light rays grows.

# %%
show("soft shadows")

# %% [markdown]
# ## Part 4: each bounce, and their sum
#
# `-o 0 -m m` keeps only the light of exactly m bounces. Bounce 0 is the lamp seen directly, bounce 1 the
# direct light, and the 2nd and 3rd bounces are what makes the ceiling and the shadows bright and colours
# the walls' light onto the bunny: light that reached the surface after hitting another one.

# %%
show("bounces")
show("accumulated bounces")
share = np.array([figs.records[f.key]["mean"] for f in figs.figures if f.series == "bounces"])
print("share of the light per bounce:", np.round(share / share.sum(), 3))

# %% [markdown]
# The same seed traces the same camera paths at `-m 1` and at `-m 5`, so their difference is exactly
# the indirect light of those paths (never negative: it is the bounces after the first).

# %%
show("direct and indirect")

# %% [markdown]
# ## Russian roulette: unbiased, yet noisier
#
# With Russian roulette a path continues with probability p and its throughput is divided by p: in
# expectation nothing changes, so deeper max depths converge to the same image, and `-m 100` is not a
# hundred bounces of work (few paths survive that long). The price is variance: the survivors carry
# weights 1/p, 1/p^2, ... Their mean is right; single pixels are noisier.

# %%
show("russian roulette")
means = [figs.records[f.key]["mean"] for f in figs.figures if f.series == "russian roulette"]
print("image mean per max depth:", np.round(means, 4))

# %% [markdown]
# ## How noise falls with spp
#
# Monte Carlo noise falls as 1 / sqrt(spp): four times the samples halve it. The mean does not move.

# %%
show("samples per pixel")

# %% [markdown]
# ## Part 5: adaptive sampling
#
# Each pixel stops once its 95 % confidence interval is within 5 % of its mean; the rate image (right)
# shows where samples went. Bright, smooth regions stop early; the shadows and the lamp's surroundings
# take the most.

# %%
p5 = [f for f in figs.figures if f.series == "adaptive sampling"][0]
fig, ax = plt.subplots(1, 2, figsize=(6, 2.4))
ax[0].imshow(cs184_tonemap(read_image(out / f"{p5.key}.exr")[..., :3]))
ax[1].imshow(plt.imread(out / f"{p5.key}_rate.png"))
for a in ax:
    a.axis("off")
plt.show()
print(json.dumps({k: figs.records[p5.key][k] for k in ("command", "mean_spp", "seconds")}, indent=1))

# %% [markdown]
# The whole set, laid out as the write-up does, is in `index.html` (open it in a browser):

# %%
print(figs.index)
assert figs.complete
