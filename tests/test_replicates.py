"""Standard errors that hold under the default sampler: the replicate design (8 independently
scrambled interleaved sequences per pixel), the ``stderr`` AOV and adaptive sampling's test."""

from __future__ import annotations

import numpy as np
import pytest

import gi_pathtracer as gp
from gi_pathtracer import replicates
from gi_pathtracer.driver.settings import RenderSettings
from gi_pathtracer.film import Film
from gi_pathtracer.sampling import Purpose, path_ids, stream_key
from gi_pathtracer.sobol import SobolSampler

K = replicates.REPLICATES


def view(scene, w, h):
    """The course's 480 x 360 view at w x h (a smaller -r would crop it)."""
    from gi_pathtracer.camera import Camera

    v = Camera.cs184(scene, 480, 360)
    return Camera(v.position, v.c2w, v.hfov, v.vfov, w, h, v.znear, v.zfar)


def test_the_t_quantile_is_scipys():
    from scipy import stats

    assert replicates.T975 == pytest.approx(stats.t.ppf(0.975, K - 1), rel=1e-12)


def test_the_replicate_se_is_the_spread_of_replicate_means():
    rng = np.random.default_rng(0)
    rgb = rng.uniform(size=(5, K, 3)) * 4  # sums of 4 samples per replicate
    n = np.full((5, K, 1), 4.0)
    sums = np.concatenate([rgb, n], axis=2).reshape(5, 4 * K)
    mean, se = replicates.pixel_se(sums)
    m_r = rgb / 4
    np.testing.assert_allclose(mean, m_r.mean(axis=1), rtol=1e-12)
    np.testing.assert_allclose(se, m_r.std(axis=1, ddof=1) / np.sqrt(K), rtol=1e-12)
    # unequal counts: the linearization estimate K/(K-1) sum (n_r/n)^2 (m_r - mu)^2
    n2 = np.arange(1, K + 1, dtype=float)
    s2 = np.concatenate([rgb[0], n2[:, None]], axis=1).reshape(4 * K)
    mu = rgb[0].sum(axis=0) / n2.sum()
    want = np.sqrt(
        K / (K - 1) * np.sum(((n2 / n2.sum())[:, None] * (rgb[0] / n2[:, None] - mu)) ** 2, axis=0)
    )
    np.testing.assert_allclose(replicates.pixel_se(s2)[1], want, rtol=1e-12)
    # a replicate without samples: no SE
    s3 = s2.copy()
    s3[3] = 0
    assert np.all(np.isnan(replicates.pixel_se(s3)[1]))


def test_replicates_are_interleaved_stratified_sequences():
    pixel = np.full(8 * K, 77)
    pid = path_ids(pixel, np.arange(8 * K))
    key = stream_key(1, Purpose.BSDF)
    plain = SobolSampler(5)
    assert np.array_equal(SobolSampler(5, replicates=0).uniform(pid, key, 2), plain.uniform(pid, key, 2))
    u = SobolSampler(5, replicates=K).uniform(pid, key, 2)
    assert not np.array_equal(u, plain.uniform(pid, key, 2))
    for r in range(K):  # samples r, r + K, ...: 8 points of a (0, 3, 2)-net of their own
        pts = u[r::K]
        assert sorted((pts[:, 0] * 8).astype(int)) == list(range(8))
        assert sorted((pts[:, 1] * 8).astype(int)) == list(range(8))
    # the replicates are scrambled independently: their first points differ
    assert len({tuple(p) for p in u[:K]}) == K
    with pytest.raises(ValueError, match="power of two"):
        SobolSampler(0, replicates=6)


def test_only_runs_that_need_an_se_render_replicates():
    assert RenderSettings(spp=16).validate().replicates == 0  # default, adaptive off at -s < 32
    assert RenderSettings(spp=64, adaptive=(64, 0.0)).validate().replicates == 0
    assert RenderSettings(spp=64).validate().replicates == K  # adaptive, Sobol'
    assert RenderSettings(spp=64, sampler="independent").validate().replicates == 0  # CS184's rule
    assert RenderSettings(spp=8, aovs=("stderr",)).validate().replicates == K
    assert RenderSettings(spp=8, aovs=("stderr",), sampler="independent").validate().replicates == K


@pytest.mark.parametrize("sampler", ["sobol", "independent"])
def test_stderr_matches_the_spread_across_seeds(cbox, sampler):
    # 20 seeds of a 24 x 18 view at 16 spp: the reported SE^2, averaged over pixels and seeds,
    # against the pixels' variance across seeds (the sampler is unbiased: variance = MSE)
    cam = view(cbox, 24, 18)
    kw = dict(spp=16, max_depth=3, resolution=(24, 18), camera=cam, aovs=("stderr",), sampler=sampler)
    runs = [gp.render(cbox, seed=s, threads=1, **kw) for s in range(20)]
    imgs = np.stack([r.image for r in runs]).astype(np.float64)
    se2 = np.stack([r.aovs["stderr"] for r in runs]).astype(np.float64) ** 2
    assert runs[0].aovs["stderr"].shape == (18, 24, 3) and np.all(np.isfinite(se2))
    lit = imgs.mean(axis=0) > 0  # black pixels have SE 0 and variance 0
    ratio = np.sqrt(se2.mean(axis=0)[lit].mean() / imgs.var(axis=0, ddof=1)[lit].mean())
    assert 0.8 < ratio < 1.2, ratio


def test_adaptive_sampling_under_sobol_stops_on_the_replicates(cbox):
    cam = view(cbox, 32, 24)
    kw = dict(spp=128, max_depth=2, resolution=(32, 24), camera=cam, adaptive=(16, 0.05), seed=4)
    r = gp.render(cbox, threads=1, **kw)
    sums = r.film.aov_sums["stderr"]
    stopped = r.film.count < 128
    assert 0.05 < stopped.mean() < 0.95
    # every stopped pixel passes the replicate test on its final sums (t with 7 dof)...
    assert np.all(replicates.converged(sums, 0.05)[stopped])
    # ... with equal replicate counts (the test waits for them)
    n_r = sums.reshape(*sums.shape[:2], K, 4)[..., 3]
    assert np.all(n_r == (r.film.count / K)[..., None])
    # a batch that is not a multiple of 8 is tested when the replicates are even again
    odd = gp.render(cbox, threads=1, **{**kw, "adaptive": (12, 0.05)})
    assert np.all((odd.counts % 24 == 0) | (odd.counts == 128))


def test_stderr_films_resume_and_merge_exactly(cbox, tmp_path):
    cam = view(cbox, 16, 12)
    kw = dict(max_depth=2, resolution=(16, 12), camera=cam, aovs=("stderr",), adaptive=(8, 0.0))
    whole = gp.render(cbox, spp=32, seed=3, **kw)
    ck = tmp_path / "half.npz"
    gp.render(cbox, spp=16, seed=3, checkpoint=str(ck), **kw)
    resumed = gp.render(cbox, spp=32, seed=3, resume=Film.load(ck), **kw)
    assert np.array_equal(resumed.image, whole.image)
    assert np.array_equal(resumed.aovs["stderr"], whole.aovs["stderr"], equal_nan=True)
    other = gp.render(cbox, spp=32, seed=4, **kw)
    merged = gp.merge([whole.film, other.film], check=True)
    sums = merged.aov_sums["stderr"].reshape(12, 16, K, 4)
    assert np.all(sums[..., 3] == 8)  # each replicate now holds both runs' samples
    assert np.allclose(sums[..., :3].sum(axis=2), merged.sum)


def test_a_checkpoint_without_replicates_is_not_resumed_with_them(cbox, tmp_path):
    cam = view(cbox, 16, 12)
    kw = dict(max_depth=1, resolution=(16, 12), camera=cam, seed=2)
    ck = tmp_path / "low.npz"
    gp.render(cbox, spp=16, checkpoint=str(ck), **kw)  # adaptive (32, 0.05) is off at -s 16
    with pytest.raises(gp.SceneError, match="replicate"):
        gp.render(cbox, spp=64, resume=Film.load(ck), **kw)


def test_gi_render_writes_the_stderr_aov(tmp_path, cbox):
    from gi_pathtracer.cli import main
    from gi_pathtracer.images import read_pixels

    from support.paths import SCENES

    out = tmp_path / "se.exr"
    args = ["-q", "-s", "16", "-m", "1", "-r", "16", "12", "--camera", "fit", "--aov", "stderr"]
    assert main([*args, "-f", str(out), str(SCENES / "cbox_spheres.dae")]) == 0
    px = read_pixels(out, "image")
    assert [c for c in px.channels if c.startswith("stderr")] == ["stderr.R", "stderr.G", "stderr.B"]
    api = gp.render(cbox, spp=16, max_depth=1, resolution=(16, 12), camera="fit", aovs="stderr")
    i = px.channels.index("stderr.R")
    np.testing.assert_array_equal(px.data[..., i : i + 3], api.aovs["stderr"])
