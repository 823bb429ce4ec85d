"""Write the teaching notebooks (run: ``python notebooks/build.py``); commit the .ipynb files.

Each notebook is small enough to run top to bottom in well under two minutes on 2 cores; CI runs
them with nbmake as part of the test command.
"""

from __future__ import annotations

import os

import nbformat as nbf

HERE = os.path.dirname(os.path.abspath(__file__))

SETUP = '''\
import inspect, time
from pathlib import Path
import numpy as np
import matplotlib.pyplot as plt
import gi_pathtracer as gp
from gi_pathtracer.teaching import course_view, display, mean_se, path_samples

ROOT = next(p for p in [Path.cwd(), *Path.cwd().parents] if (p / "scenes").is_dir())
scene = gp.load_scene(ROOT / "scenes" / "cbox_spheres.dae")
W, H = 160, 120
cam = course_view(scene, W, H)  # the course's 480 x 360 view, at a third of the resolution

def render(s=scene, spp=16, **kw):
    kw.setdefault("adaptive", (spp, 0.0))
    return gp.render(s, spp=spp, resolution=(W, H), camera=course_view(s, W, H), seed=kw.pop("seed", 1), **kw)

def show(images, titles, size=3.2):
    fig, axes = plt.subplots(1, len(images), figsize=(size * len(images), size * 0.8))
    for ax, img, title in zip(np.atleast_1d(axes), images, titles):
        ax.imshow(display(img)); ax.set_title(title); ax.axis("off")
    plt.tight_layout(); plt.show()
'''


def notebook(cells: list[tuple[str, str]]) -> nbf.NotebookNode:
    nb = nbf.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.cells = [nbf.v4.new_markdown_cell(src) if kind == "md" else nbf.v4.new_code_cell(src) for kind, src in cells]
    return nb


NOTEBOOKS = {
    "01_rendering_equation.ipynb": [
        ("md", "# The rendering equation in three functions\n\n"
               "CS184's path tracer estimates the light reaching the camera as\n\n"
               "`est_radiance_global_illumination = zero_bounce_radiance + at_least_one_bounce_radiance`,\n\n"
               "where `at_least_one_bounce_radiance` adds `one_bounce_radiance` (direct light) at every vertex "
               "and recurses. Here are the three functions as `gi_pathtracer` writes them, then their images."),
        ("code", SETUP),
        ("code", "from gi_pathtracer.integrators.recursive import RecursiveIntegrator\n"
                 "print(inspect.getsource(RecursiveIntegrator.est_radiance_global_illumination))\n"
                 "print(inspect.getsource(RecursiveIntegrator.zero_bounce_radiance))"),
        ("md", "**Zero, one and at-least-one bounce.** `-m 0` keeps only emission; `-m 1 -o 0` only the light of "
               "exactly one bounce (direct light); `-m 5` minus `-m 0` is everything that bounced at least once."),
        ("code", "zero = render(max_depth=0, spp=4).image\n"
                 "one = render(max_depth=1, accumulate=False, spp=32, light_samples=2).image\n"
                 "full = render(max_depth=5, spp=32, light_samples=2).image\n"
                 "show([zero, one, full - zero, full], ['zero bounce', 'one bounce (direct)', 'at least one bounce', 'all (m = 5)'])"),
        ("md", "**Per-bounce decomposition.** With `-o 0`, `-m k` renders only the light of exactly k bounces. "
               "The images for k = 0..5 add up to the accumulated `-m 5` image: the sums agree within their "
               "measured standard errors."),
        ("code", "parts = [render(max_depth=k, accumulate=False, spp=32, light_samples=2, seed=10 + k).image for k in range(6)]\n"
                 "show(parts[1:], [f'exactly {k} bounce' + ('s' if k > 1 else '') for k in range(1, 6)], size=2.6)\n"
                 "total = np.sum(parts, axis=0)\n"
                 "print('image mean of the sum of bounces:', total.mean(), ' accumulated m = 5:', full.mean())"),
        ("code", "# The same check as a z-test on independent path samples (what tests/test_gi.py does):\n"
                 "acc = path_samples(scene, 20000, seed=1, max_ray_depth=5)\n"
                 "ks = [path_samples(scene, 20000, seed=2 + k, max_ray_depth=k, accumulate_bounces=False) for k in range(6)]\n"
                 "m_acc, se_acc = mean_se(acc)\n"
                 "m_sum = sum(mean_se(x)[0] for x in ks); se_sum = np.sqrt(sum(mean_se(x)[1] ** 2 for x in ks))\n"
                 "z = (m_acc - m_sum) / np.hypot(se_acc, se_sum)\n"
                 "print('z per channel:', np.round(z, 2)); assert np.all(np.abs(z) < 4)\n"
                 "share = np.array([mean_se(x)[0].mean() for x in ks]); share /= share.sum()\n"
                 "plt.bar(range(6), share); plt.xlabel('bounces'); plt.ylabel('share of the image'); plt.show()"),
    ],
    "02_direct_lighting.ipynb": [
        ("md", "# Direct lighting: uniform hemisphere vs light sampling\n\n"
               "`estimate_direct_lighting_hemisphere` (`-H`) shoots uniform directions and counts the emission they "
               "hit; `estimate_direct_lighting_importance` samples points on the lights. Same expectation (in "
               "`--physical` mode), very different noise."),
        ("code", SETUP),
        ("code", "ref = render(max_depth=1, spp=256, light_samples=4, mode='physical', seed=99).image  # reference\n"
                 "hem = render(max_depth=1, spp=16, light_samples=4, mode='physical', hemisphere=True).image\n"
                 "imp = render(max_depth=1, spp=16, light_samples=4, mode='physical').image\n"
                 "rmse = lambda a: float(np.sqrt(np.mean((a - ref) ** 2)))\n"
                 "show([hem, imp, ref], [f'hemisphere, RMSE {rmse(hem):.3f}', f'light sampling, RMSE {rmse(imp):.3f}', 'reference'])\n"
                 "print(f'equal samples: hemisphere sampling has {rmse(hem) / rmse(imp):.1f}x the error of light sampling')"),
        ("md", "**Why the CS184 images differ.** In the course code the lamp is described twice: an *area light* "
               "that light sampling sees, and an emissive *quad* that rays (and `-H`) see. Its area-light pdf is also "
               "too small by the distance to the light, which brightens every light-sampled surface by that distance "
               "(about 1.5x on the floor). `--physical` makes it one lamp with the correct pdf."),
        ("code", "cs_imp = render(max_depth=1, spp=64, light_samples=4).image\n"
                 "cs_hem = render(max_depth=1, spp=64, light_samples=4, hemisphere=True).image\n"
                 "show([cs_imp, cs_hem, imp], ['cs184: light sampling', 'cs184: -H', 'physical'])\n"
                 "floor = (slice(H - 22, H - 4), slice(W // 4, 3 * W // 4))\n"
                 "print('floor brightness, cs184 light sampling / physical:', cs_imp[floor].mean() / ref[floor].mean())"),
    ],
    "03_russian_roulette.ipynb": [
        ("md", "# Russian roulette\n\n"
               "After each bounce a path continues with probability p and, if it does, is divided by p. The estimate "
               "stays unbiased for any p; p trades time against noise. CS184 also *forces* the first bounce "
               "(the camera ray's hit always continues when m > 1)."),
        ("code", SETUP),
        ("code", "ps = [0.2, 0.35, 0.5, 0.7, 0.85, 1.0]\n"
                 "means, ses, variances, times = [], [], [], []\n"
                 "for i, p in enumerate(ps):\n"
                 "    t = time.perf_counter()\n"
                 "    x = path_samples(scene, 20000, seed=i, max_ray_depth=12, rr=p).mean(axis=1)\n"
                 "    times.append(time.perf_counter() - t)\n"
                 "    m, s = mean_se(x); means.append(m); ses.append(s); variances.append(x.var())\n"
                 "fig, ax = plt.subplots(1, 3, figsize=(12, 3.2))\n"
                 "ax[0].errorbar(ps, means, yerr=np.array(ses) * 2, fmt='o'); ax[0].set_title('mean +- 2 SE: unbiased')\n"
                 "ax[1].plot(ps, variances, 'o-'); ax[1].set_title('variance per path')\n"
                 "ax[2].plot(ps, times, 'o-'); ax[2].set_title('seconds for 20000 paths')\n"
                 "for a in ax: a.set_xlabel('continuation probability')\n"
                 "plt.tight_layout(); plt.show()\n"
                 "z = (np.array(means) - means[-1]) / np.hypot(ses, ses[-1]); print('z vs p = 1:', np.round(z, 2))\n"
                 "assert np.all(np.abs(z) < 4)"),
        ("md", "**Efficiency** is 1 / (variance x time): the best p balances the two."),
        ("code", "eff = 1 / (np.array(variances) * np.array(times))\n"
                 "plt.plot(ps, eff / eff.max(), 'o-'); plt.xlabel('continuation probability'); plt.ylabel('relative efficiency'); plt.show()"),
        ("md", "**The forced first bounce.** Without it a low p often stops at the camera ray's hit, so the "
               "first indirect bounce -- most of the indirect light -- is carried by few, heavily weighted paths. "
               "Look at the light of exactly two bounces (`-m 2 -o 0`): same mean, much more variance."),
        ("code", "s = dict(max_ray_depth=2, accumulate_bounces=False, rr=0.3)\n"
                 "on = path_samples(scene, 40000, seed=40, **s).mean(axis=1)\n"
                 "off = path_samples(scene, 40000, seed=41, forced_first_bounce=False, **s).mean(axis=1)\n"
                 "for name, x in (('forced', on), ('not forced', off)):\n"
                 "    m, se = mean_se(x); print(f'{name:11s} mean {m:.4f} +- {se:.4f}   variance {x.var():.5f}')\n"
                 "print(f'variance without / with the forced bounce: {off.var() / on.var():.1f}x')"),
    ],
    "04_recursive_vs_wavefront.ipynb": [
        ("md", "# One estimator, two forms\n\n"
               "`integrators/recursive.py` follows the lecture: one ray at a time, recursion for bounces. "
               "`integrators/wavefront.py` runs the same steps for a whole batch of paths, with throughput arrays "
               "and Russian-roulette masks. Both draw every random number from the same (path, bounce, purpose) "
               "stream, so with one seed they trace the very same paths."),
        ("code", SETUP),
        ("code", "from gi_pathtracer.integrators.recursive import RecursiveIntegrator\n"
                 "from gi_pathtracer.integrators.wavefront import WavefrontIntegrator\n"
                 "print(inspect.getsource(RecursiveIntegrator.at_least_one_bounce_radiance))"),
        ("code", "src = inspect.getsource(WavefrontIntegrator.Li)\n"
                 "print(src[src.index('# at_least_one_bounce_radiance'):])"),
        ("md", "**Same paths, same numbers; very different speed.**"),
        ("code", "n = 300\n"
                 "t = time.perf_counter(); rec = path_samples(scene, n, seed=5, integrator='recursive', max_ray_depth=5); t_rec = time.perf_counter() - t\n"
                 "t = time.perf_counter(); wav = path_samples(scene, n, seed=5, max_ray_depth=5); t_wav = time.perf_counter() - t\n"
                 "print('largest difference per path:', np.abs(rec - wav).max())\n"
                 "big = 60000; t = time.perf_counter(); path_samples(scene, big, seed=6, max_ray_depth=5); t_big = time.perf_counter() - t\n"
                 "print(f'recursive: {n / t_rec:,.0f} paths/s    wavefront: {big / t_big:,.0f} paths/s ({(big / t_big) / (n / t_rec):.0f}x)')"),
        ("md", "**Convergence.** Monte Carlo error falls as 1/sqrt(samples): on a log-log plot the RMSE against a "
               "reference has slope -1/2."),
        ("code", "ref = render(max_depth=3, spp=1024, light_samples=2, seed=100).image\n"
                 "spps = [2, 4, 8, 16, 32, 64]\n"
                 "err = [np.sqrt(np.mean((render(max_depth=3, spp=s, light_samples=2, seed=s).image - ref) ** 2)) for s in spps]\n"
                 "slope = np.polyfit(np.log(spps), np.log(err), 1)[0]\n"
                 "plt.loglog(spps, err, 'o-', label=f'measured, slope {slope:.2f}')\n"
                 "plt.loglog(spps, err[0] * (np.array(spps) / spps[0]) ** -0.5, '--', label='slope -1/2')\n"
                 "plt.xlabel('samples per pixel'); plt.ylabel('RMSE'); plt.legend(); plt.show()\n"
                 "assert -0.65 < slope < -0.35"),
    ],
    "05_adaptive_sampling.ipynb": [
        ("md", "# Adaptive sampling\n\n"
               "CS184 stops sampling a pixel when the 95 % confidence interval of its illuminance is within "
               "`TOL` of its mean (`1.96 sigma / sqrt(n) <= TOL mu`), checked every `B` samples (`-a B TOL`, "
               "default 32 0.05). The sample-rate image shows where the samples went: blue few, red all."),
        ("code", SETUP),
        ("code", "from gi_pathtracer.output import rate_image\n"
                 "ref = render(max_depth=3, spp=1024, light_samples=2, seed=7).image\n"
                 "t = time.perf_counter(); fixed = render(max_depth=3, spp=256, light_samples=2, seed=8); t_fixed = time.perf_counter() - t\n"
                 "t = time.perf_counter(); adapt = render(max_depth=3, spp=256, light_samples=2, seed=9, adaptive=(32, 0.05)); t_adapt = time.perf_counter() - t\n"
                 "rmse = lambda a: float(np.sqrt(np.mean((a - ref) ** 2)))\n"
                 "fig, ax = plt.subplots(1, 3, figsize=(11, 3))\n"
                 "ax[0].imshow(display(adapt.image)); ax[0].set_title('adaptive')\n"
                 "ax[1].imshow(rate_image(adapt.counts, 256)); ax[1].set_title('sample rate')\n"
                 "ax[2].hist(adapt.counts.ravel(), bins=8); ax[2].set_title('samples per pixel')\n"
                 "for a in ax[:2]: a.axis('off')\n"
                 "plt.tight_layout(); plt.show()\n"
                 "print(f'fixed 256 spp: {t_fixed:.1f} s, RMSE {rmse(fixed.image):.4f}')\n"
                 "print(f'adaptive:      {t_adapt:.1f} s, RMSE {rmse(adapt.image):.4f}, {adapt.counts.mean():.0f} spp on average')"),
        ("md", "Flat, converged regions (the lamp, the black outside of the box, smooth walls) stop after the first "
               "batch; the noisy regions (penumbrae, the spheres' shadowed sides) get all the samples. The stopping "
               "rule looks at the samples it stops on, so it is very slightly biased; the image mean stays within "
               "its statistical error (tests/test_production.py checks it)."),
    ],
}


def main() -> None:
    for name, cells in NOTEBOOKS.items():
        nbf.write(notebook(cells), os.path.join(HERE, name))


if __name__ == "__main__":
    main()
