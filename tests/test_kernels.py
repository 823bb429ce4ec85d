"""The compiled kernels (`gi_pathtracer.kernels`) equal the NumPy expressions they replace, bit
for bit, and run only where no term they fuse is overridden.

Each test computes the same thing twice, once with the kernels and once with
``kernels.ENABLED = False`` (the NumPy expressions), and compares the arrays exactly. The golden
images (`test_golden.py`) are rendered with the kernels on, so they check the same thing on
whole renders.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

import gi_pathtracer as gp
from gi_pathtracer import kernels
from gi_pathtracer.check import variants
from gi_pathtracer.integrators import make_context
from gi_pathtracer.integrators.common import shading_point
from gi_pathtracer.integrators.wavefront import WavefrontIntegrator
from gi_pathtracer.modes import get_mode
from gi_pathtracer.sampling import Purpose, light_sample_index, stream_key
from gi_pathtracer.sobol import SobolSampler

from support.paths import SCENES

pytestmark = pytest.mark.skipif(not kernels.WANTED, reason="GI_PATHTRACER_KERNELS=0 is set")


def both(monkeypatch, fn):
    """`fn()` with the kernels, then with the NumPy expressions."""
    with_kernels = fn()
    monkeypatch.setattr(kernels, "ENABLED", False)
    without = fn()
    monkeypatch.setattr(kernels, "ENABLED", True)
    return with_kernels, without


@pytest.mark.parametrize("dims", [1, 2, 3, 5])
@pytest.mark.parametrize("replicates", [0, 4])
def test_sobol_points_are_the_numpy_bits(monkeypatch, dims, replicates):
    """`kernels.owen_sobol_points` = `SobolSampler`'s NumPy passes: per-path streams
    (`uniform`) and one light's n samples per path (`uniform_samples`), odd and even dims."""
    rng = np.random.default_rng(dims)
    sampler = SobolSampler(seed=11, replicates=replicates)
    pid = (rng.integers(0, 5000, 3000).astype(np.uint64) << np.uint64(20)) | rng.integers(0, 64, 3000).astype(
        np.uint64
    )
    streams = stream_key(2, Purpose.LIGHT, light_sample_index(0, np.arange(16)))
    keys = rng.integers(0, 1 << 40, pid.size).astype(np.uint64)  # a stream per path
    for call in (
        lambda: sampler.uniform(pid, stream_key(1, Purpose.BSDF), dims),
        lambda: sampler.uniform(pid, keys, dims),
        lambda: sampler.uniform_samples(pid, streams, dims),
    ):
        fast, slow = both(monkeypatch, call)
        assert fast.dtype == slow.dtype == np.float32
        np.testing.assert_array_equal(fast, slow)


def _shading_points(mode: str, scene_file: str = "CBspheres_lambertian.dae", n_points: int = 4000):
    """A context and real shading points: hits of rays in every direction from the middle of
    the box (the ceiling's points, behind the light, get no shadow rays)."""
    scene = gp.load_scene(SCENES / scene_file)
    ctx = make_context(scene, get_mode(mode), seed=5, sampler="sobol", light_samples=16)
    rng = np.random.default_rng(3)
    center = np.mean(scene.bounds(), axis=0)
    d = rng.standard_normal((n_points, 3)).astype(np.float32)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    o = np.broadcast_to(center, d.shape).astype(np.float32)
    hits = ctx.accel.intersect(o, d)
    h = np.nonzero(hits.hit)[0]
    ids = np.arange(h.size, dtype=np.uint64)
    return ctx, shading_point(hits.take(h), d[h], ctx.mode, ctx.scene.materials, ids, 1)


@pytest.mark.parametrize("mode", ["cs184", "physical"])
@pytest.mark.parametrize("n", [1, 16])
def test_area_light_samples_are_the_numpy_bits(monkeypatch, mode, n):
    """`kernels.area_light_samples` = `DirectLighting.light_samples`'s NumPy expressions: the
    weighted samples, directions, pdfs, validity and the shadow rays, exactly (both modes: the
    cs184 pdf quirk and the geometric side test of physical mode)."""
    ctx, sp = _shading_points(mode)
    integ = WavefrontIntegrator(ctx)
    i = next(j for j, e in enumerate(ctx.lights.emitters) if type(e).__name__ == "AreaEmitter")
    assert integ._fuses_area_light(i, len(sp) * n)
    u = ctx.sampler.uniform_samples(sp.path_id, stream_key(1, Purpose.LIGHT, np.arange(n)), 2)
    fast, slow = both(monkeypatch, lambda: integ.light_samples(sp, i, n, u))
    for a, b in zip(fast[:5], slow[:5], strict=True):
        np.testing.assert_array_equal(a, b)
    for a, b in zip(fast[5], slow[5], strict=True):  # the shadow rays (o, d, t_max)
        np.testing.assert_array_equal(a, b)
    assert 0 < fast[4].size < len(sp) * n  # some samples get no ray, so the compaction is tested


@pytest.mark.parametrize(
    "settings",
    [
        dict(light_samples=16, max_depth=3),
        dict(light_samples=1, max_depth=5, mode="physical", mis=True),
        dict(light_samples=4, max_depth=2, mode="physical", sampler="independent"),
    ],
)
def test_whole_renders_are_the_same_bits(monkeypatch, settings):
    """A render with the kernels is the render without them, bit for bit."""
    scene = gp.load_scene(SCENES / "CBspheres_lambertian.dae")

    def render():
        return gp.render(scene, resolution=(40, 30), spp=4, seed=2, threads=2, **settings).image

    fast, slow = both(monkeypatch, render)
    np.testing.assert_array_equal(fast, slow)


def test_an_overridden_term_turns_the_kernel_off():
    """A gi-check variant that overrides a term the kernel fuses (the light-sample weight, the
    shadow ray, the cosine) renders through the NumPy expressions, so its slip is in the image."""
    ctx, sp = _shading_points("cs184")
    for cls in (variants.LightSamplesNotAveraged, variants.ShadowRayNoOffset, variants.CosineInWorldFrame):
        assert not cls(ctx)._fuses_area_light(0, 10**6), cls.__name__
    assert WavefrontIntegrator(ctx)._fuses_area_light(0, 10**6)
    assert not WavefrontIntegrator(ctx)._fuses_area_light(0, kernels.MIN_ROWS - 1)  # tiny batches: NumPy


def test_the_environment_variable_turns_the_kernels_off():
    """``GI_PATHTRACER_KERNELS=0`` runs the NumPy expressions (the reference, and the
    benchmark's "without kernels") and does not import numba; otherwise a small render keeps the
    NumPy (loading would cost more than it saves) and a large one loads the kernels."""
    code = (
        "import sys; from gi_pathtracer import kernels; kernels.warm_up(); "
        "print(kernels.ENABLED, 'numba' in sys.modules, kernels.wants(48 * 36 * 4), kernels.wants(1 << 22))"
    )
    env = {**os.environ, "GI_PATHTRACER_KERNELS": "0"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False", "False", "False"]
    code = (
        "import sys; from gi_pathtracer import kernels; import gi_pathtracer.cli; "
        "print('numba' in sys.modules, kernels.wants(48 * 36 * 4), kernels.wants(1 << 22))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False", "True"]  # nothing loaded by importing the CLI


@pytest.mark.parametrize("culled", [False, True])
def test_sphere_occlusion_is_the_numpy_answer(monkeypatch, culled):
    """`kernels.spheres_block` blocks exactly the rays `Accel.occluded`'s NumPy sphere tests
    block: segments from the box's middle toward random points, many of them grazing or
    ending inside the spheres (with and without the per-point cull)."""
    ctx, sp = _shading_points("cs184", n_points=6000)
    accel = ctx.accel
    rng = np.random.default_rng(8)
    m = len(sp)
    o = accel.spawn(sp.isect.p, sp.ng, -sp.ng)
    target = accel.sphere_center[rng.integers(0, accel.sphere_radius.size, m)]
    target = target + rng.normal(0, 1, (m, 3)) * accel.sphere_radius.max()
    d = (target - o).astype(np.float32)
    t_max = rng.uniform(0.2, 1.0, m).astype(np.float32)
    cand = accel.spheres_near_segments(sp.isect.p, np.mean(target, axis=0), 10.0) if culled else None
    fast, slow = both(monkeypatch, lambda: accel.occluded(o, d, t_max, sphere_candidates=cand))
    np.testing.assert_array_equal(fast, slow)
    assert 0.1 < fast.mean() < 0.9
    for cls in (variants._FarRootAccel, variants._AnyRootAccel):
        assert not variants._with_accel(ctx, cls).accel._compiled_sphere_tests(10**6)
    assert accel._compiled_sphere_tests(10**6)


def test_sphere_hits_are_the_numpy_hits(monkeypatch):
    """`kernels.spheres_nearest` gives `Accel.intersect` the same hits as its NumPy sphere loop:
    distances, primitives, materials, normals and points, for rays from the box's surfaces in
    every direction and toward the spheres, and rays that start inside a sphere."""
    ctx, sp = _shading_points("physical", n_points=6000)
    accel = ctx.accel
    rng = np.random.default_rng(9)
    m = len(sp)
    aim = accel.sphere_center[rng.integers(0, accel.sphere_radius.size, m)] - sp.isect.p
    d = np.where(rng.random((m, 1)) < 0.5, aim, rng.standard_normal((m, 3))).astype(np.float32)
    inside = accel.sphere_center[0] + rng.uniform(-0.3, 0.3, (500, 3)) * accel.sphere_radius[0]
    o = np.concatenate([accel.spawn(sp.isect.p, sp.ng, d), inside.astype(np.float32)])
    d = np.concatenate([d, rng.standard_normal((500, 3)).astype(np.float32)])
    fast, slow = both(monkeypatch, lambda: accel.intersect(o, d))
    for name in ("hit", "t", "p", "ng", "ns", "material", "prim"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(slow, name), err_msg=name)
    assert 0.2 < np.mean(fast.prim >= accel.n_tri) < 0.8


def test_a_mutated_numpy_function_turns_its_kernel_off(monkeypatch):
    """A test that replaces a NumPy function a kernel fuses (the self-test's teeth do, to see the
    self-test fail) gets the NumPy, with its change: `kernels.unchanged`."""
    from gi_pathtracer import sobol
    from gi_pathtracer.modes import Mode

    ctx, _ = _shading_points("cs184")
    integ = WavefrontIntegrator(ctx)
    assert integ._fuses_area_light(0, 10**6)
    assert kernels.unchanged(sobol._NUMPY_PASSES, ctx.sampler)
    monkeypatch.setattr(Mode, "area_light_pdf", lambda self, dist, cos, area: dist)
    monkeypatch.setattr(sobol, "_to_float", lambda r: r)
    assert not integ._fuses_area_light(0, 10**6)
    assert not kernels.unchanged(sobol._NUMPY_PASSES, ctx.sampler)


def test_row_gathers_are_np_take(monkeypatch):
    """`vec.take` through `kernels.take_rows3` is ``np.take(a, idx, axis=0)``: the same rows for
    indices and masks, negative indices counted from the end, and an out-of-bounds index an
    IndexError, not a wild read."""
    from gi_pathtracer.vec import take

    rng = np.random.default_rng(4)
    a = rng.random((5000, 3)).astype(np.float32)
    idx = rng.integers(-5000, 5000, 3000)
    mask = rng.random(5000) < 0.5
    for sel in (idx, mask):
        fast, slow = both(monkeypatch, lambda sel=sel: take(a, sel))
        np.testing.assert_array_equal(fast, slow)
        np.testing.assert_array_equal(
            fast, np.take(a, np.flatnonzero(sel) if sel.dtype == bool else sel, axis=0)
        )
    with pytest.raises(IndexError):
        take(a, np.append(idx, 5000))


@pytest.mark.parametrize("n", [2, 5, 16])
def test_per_point_sums_are_einsums(monkeypatch, n):
    """`direct.per_point_sum` through `kernels.per_point_sums` adds in einsum's order: the same bits."""
    from gi_pathtracer.integrators.direct import per_point_sum

    x = np.random.default_rng(n).standard_normal((3000 * n, 3)).astype(np.float32)
    fast, slow = both(monkeypatch, lambda: per_point_sum(x, 3000, n))
    np.testing.assert_array_equal(fast, slow)


def test_row_arithmetic_is_the_numpy_arithmetic(monkeypatch):
    """`vec.dot`, `vec.scale` and `wavefront.add_rows` through their kernels: the same bits as
    the matrix-vector product, the column passes and the channel-wise fancy additions."""
    from gi_pathtracer.integrators.wavefront import add_rows
    from gi_pathtracer.vec import dot, scale

    rng = np.random.default_rng(6)
    a, b = rng.standard_normal((2, 4000, 3)).astype(np.float32)
    s = rng.standard_normal(4000).astype(np.float32)
    for fn in (lambda: dot(a, b), lambda: scale(a, s)):
        fast, slow = both(monkeypatch, fn)
        assert fast.dtype == slow.dtype == np.float32
        np.testing.assert_array_equal(fast, slow)
    idx = rng.permutation(9000)[:4000]

    def added():
        L = rng.standard_normal((3, 9000)).astype(np.float32)
        add_rows(L, idx, a)
        return L

    state = rng.bit_generator.state
    fast = added()
    rng.bit_generator.state = state
    monkeypatch.setattr(kernels, "ENABLED", False)
    np.testing.assert_array_equal(fast, added())
    monkeypatch.setattr(kernels, "ENABLED", True)
    with pytest.raises(IndexError):
        add_rows(np.zeros((3, 10), np.float32), np.arange(100), a[:100])


@pytest.mark.parametrize("mode", ["cs184", "physical"])
def test_shading_frames_are_the_numpy_frames(monkeypatch, mode):
    """`kernels.shading_frames` = `shading_frame`'s NumPy passes: the frame, wo and the
    viewer-side geometric normal, exactly, at real hits (glass spheres included: a refractive
    normal is not turned) and at made-up ones with normals of any length and side (zero rows
    and back faces included)."""
    from gi_pathtracer.accel import Hits
    from gi_pathtracer.integrators.common import _fuses_shading_frame, shading_frame

    ctx, sp = _shading_points(mode, "cbox_mirror_glass.dae")
    rng = np.random.default_rng(8)
    k = 5000
    ns = rng.standard_normal((k, 3)).astype(np.float32) * rng.choice([0, 1e-3, 1, 40], (k, 1)).astype(
        np.float32
    )
    made_up = Hits(
        np.ones(k, bool),
        np.ones(k, np.float32),
        np.zeros((k, 3), np.float32),
        rng.standard_normal((k, 3)).astype(np.float32),
        ns,
        rng.integers(0, len(ctx.scene.materials), k).astype(np.int32),
        np.zeros(k, np.int32),
    )
    d = rng.standard_normal((k, 3)).astype(np.float32)
    real_d = -sp.frame.to_world(sp.wo)
    for hits, rays in ((sp.isect, real_d), (made_up, d)):
        assert _fuses_shading_frame(hits)
        fast, slow = both(
            monkeypatch, lambda h=hits, r=rays: shading_frame(h, r, ctx.mode, ctx.scene.materials)
        )
        for a, b in zip(
            (fast[0].x, fast[0].y, fast[0].z, *fast[1:]),
            (slow[0].x, slow[0].y, slow[0].z, *slow[1:]),
            strict=True,
        ):
            assert a.dtype == np.float32
            np.testing.assert_array_equal(a, b)


def test_a_mutated_frame_turns_the_shading_frame_kernel_off(monkeypatch):
    """A replaced `Frame.to_local` (the frame's NumPy) is what the shading frame then uses."""
    from gi_pathtracer.integrators.common import _fuses_shading_frame
    from gi_pathtracer.sampling import Frame

    _, sp = _shading_points("physical")
    assert _fuses_shading_frame(sp.isect)
    monkeypatch.setattr(Frame, "to_local", lambda self, w: w)
    assert not _fuses_shading_frame(sp.isect)


@pytest.mark.parametrize("n", [1, 4])
def test_frame_changes_are_the_numpy_sums(monkeypatch, n):
    """`Frame.to_world` / `Frame.to_local` through `kernels.frames_to_world` / `frames_to_local`,
    one frame per row or n rows per frame: the same bits as the column passes of the repeated
    frames."""
    from gi_pathtracer.sampling import Frame

    rng = np.random.default_rng(n)
    frame = Frame(rng.standard_normal((3000, 3)).astype(np.float32))
    w = rng.standard_normal((3000 * n, 3)).astype(np.float32)
    assert frame._compiled(w, n)
    for fn in (lambda: frame.to_world(w, n), lambda: frame.to_local(w, n)):
        fast, slow = both(monkeypatch, fn)
        assert fast.dtype == slow.dtype == np.float32
        np.testing.assert_array_equal(fast, slow)
    np.testing.assert_array_equal(frame.to_local(w, n), frame.repeat(n).to_local(w))


def test_the_sobol_kernels_arithmetic_is_the_tables():
    """The Sobol' kernel's table-free forms are the NumPy's tables: ``rev(C1 i)`` as five masked
    shift-XORs (both are linear over GF(2), so the 32 unit vectors prove it; random numbers
    check the test) and the float conversion as the top 24 bits times 2^-24."""
    from gi_pathtracer import sobol
    from gi_pathtracer.kernels import sobol as compiled

    basis = np.uint32(1) << np.arange(32, dtype=np.uint32)
    rand = np.random.default_rng(9).integers(0, 2**32, 2000, dtype=np.uint64).astype(np.uint32)
    for x in (basis, rand):
        np.testing.assert_array_equal([compiled._sobol1_reversed(v) for v in x], sobol._sobol1_reversed(x))
        np.testing.assert_array_equal([compiled._to_float(v) for v in x], sobol._to_float(x))
