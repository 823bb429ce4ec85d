"""Diffuse image textures (glTF base-colour maps, OBJ/MTL map_Kd, `Material(texture=...)`):
a checkerboard glTF written here shows its checkers in the albedo AOV and in the image, in both
modes, with the exact albedo inside each square and bilinear filtering in expectation."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import trimesh
from PIL import Image

import gi_pathtracer as gp
from gi_pathtracer.textures import _ray_uniforms

DARK, LIGHT = 40, 220  # sRGB 8-bit values of the two checker colours
SQUARES, TEXELS = 4, 8  # 4 x 4 squares of 8 x 8 texels: a 32 x 32 image


def _linear(c8: int) -> float:
    c = c8 / 255
    return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4


def checker_image() -> np.ndarray:
    """(32, 32) uint8, row 0 at the top: square (row i, column j) is LIGHT when i + j is even."""
    i = np.arange(SQUARES * TEXELS) // TEXELS
    return np.where((i[:, None] + i[None, :]) % 2 == 0, LIGHT, DARK).astype(np.uint8)


def checker_gltf(path) -> None:
    """A 2 x 2 quad at y = 0 facing +Y, its UVs spanning the image once, written as .glb."""
    v = np.array([[-1, 0, 1], [1, 0, 1], [1, 0, -1], [-1, 0, -1]], float)  # x right, -z away
    f = np.array([[0, 1, 2], [0, 2, 3]])
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)  # image bottom at z = +1
    img = Image.fromarray(np.repeat(checker_image()[..., None], 3, axis=2))
    material = trimesh.visual.material.PBRMaterial(baseColorTexture=img, metallicFactor=0.0)
    mesh = trimesh.Trimesh(
        v, f, visual=trimesh.visual.TextureVisuals(uv=uv, material=material), process=False
    )
    mesh.export(path)


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    path = tmp_path_factory.mktemp("tex") / "checker.glb"
    checker_gltf(path)
    sun = gp.Light("directional", color=(1, 1, 1), direction=(0, 1, 0))
    s = gp.load_scene(path, lights=[sun])
    assert s.textures, "the glTF's base-colour map became a texture"
    return s


def _camera(res=(64, 64)):
    # straight down at the quad, the image's top (z = -1) at the frame's top
    return gp.Camera.look_at(eye=(0, 4, 0), target=(0, 0, 0), up=(0, 0, -1), fov=30, resolution=res)


@pytest.mark.parametrize("mode", ["cs184", "physical"])
def test_a_checkerboard_gltf_shows_its_checkers_in_the_albedo_aov_and_the_image(scene, mode):
    res = (64, 64)
    r = gp.render(
        scene,
        camera=_camera(res),
        spp=16,
        max_depth=1,
        mode=mode,
        aovs=("albedo", "coverage"),
        resolution=res,
        threads=1,
        adaptive=(1, 0.0),
    )
    albedo = r.aovs["albedo"][..., 0]
    # the quad's footprint: pixels whose centre sees the quad
    cam = _camera(res)
    half = 4 * np.tan(np.radians(15))  # half-width of the view at the quad (hfov 30)
    xs = (np.arange(res[0]) + 0.5) / res[0] * 2 * half - half  # world x of pixel centres
    texel = (xs + 1) / 2 * SQUARES * TEXELS  # texel coordinate (column; rows alike)
    inside = (texel > 1.0) & (texel < SQUARES * TEXELS - 1.0)
    frac = texel % TEXELS
    deep = inside & (frac > 1.5) & (frac < TEXELS - 1.5)  # a pixel's samples all in one square
    assert deep.sum() > 10 and cam is not None
    sq = (texel // TEXELS).astype(int)
    want = np.where((sq[:, None] + sq[None, :]) % 2 == 0, _linear(LIGHT), _linear(DARK))
    cells = deep[:, None] & deep[None, :]
    np.testing.assert_allclose(albedo[cells], want[cells], rtol=1e-5)  # exact inside the squares
    # the image: L = albedo E / pi for the sun straight above (m = 1), exact there too
    np.testing.assert_allclose(r.image[..., 0][cells], want[cells] / np.pi, rtol=1e-5)
    assert set(np.unique(np.round(want[cells], 6))) == {round(_linear(LIGHT), 6), round(_linear(DARK), 6)}


def test_stochastic_bilinear_filtering_has_the_bilinear_mean():
    """Between two texel centres the picked albedo averages to the linear interpolation (a
    z-test over the hash's choices), and the hash's uniforms are uniform (chi-square)."""
    import scipy.stats as st

    from gi_pathtracer.textures import Texels

    n = 200_000
    rng = np.random.default_rng(5)
    o = rng.normal(size=(n, 3)).astype(np.float32)
    d = rng.normal(size=(n, 3)).astype(np.float32)
    u1, u2 = _ray_uniforms(o, d)
    for u in (u1, u2):
        counts = np.bincount((u * 20).astype(int), minlength=20)
        assert st.chisquare(counts).pvalue > 1e-3
    # a 2 x 1 texture: texel 0 = 0, texel 1 = 1; the hit at u = 0.25 + 0.5 t lies a fraction t
    # of the way from centre 0 to centre 1
    faces = np.array([[0, 1, 2]], np.int32)
    uvs = np.array([[0, 0.5], [1, 0.5], [0, 0.5]], np.float32)
    texels = Texels(np.array([1]), np.array([2]), np.array([1]), uvs, faces)
    for t in (0.1, 0.5, 0.8):
        bu = np.full(n, 0.25 + 0.5 * t)
        m = texels.pick(np.zeros(n, np.int64), np.zeros(n, np.int64), bu, np.zeros(n), o, d)
        value = (m == 2).astype(float)  # texel 1 is material 2
        se = value.std() / np.sqrt(n)
        assert abs(value.mean() - t) < 4 * se


def test_code_built_texture_and_obj_map_kd(tmp_path):
    img = np.repeat(checker_image()[..., None], 3, axis=2)
    Image.fromarray(img).save(tmp_path / "checker.png")
    m = gp.Material("checker", texture=tmp_path / "checker.png")  # read with OpenImageIO
    assert m.texture.shape == (32, 32, 3) and m.texture.dtype == np.float32
    np.testing.assert_allclose(m.texture[0, 0], _linear(LIGHT), rtol=1e-5)
    v = np.array([[-1, 0, 1], [1, 0, 1], [1, 0, -1], [-1, 0, -1]], float)
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    scene = gp.SceneBuilder().add_mesh((v, [[0, 1, 2], [0, 2, 3]]), m, uv=uv).build()
    assert list(scene.textures) == [0] and scene.uvs.shape == (4, 2)
    with pytest.raises(ValueError, match="uv must be a finite"):
        gp.SceneBuilder().add_mesh((v, [[0, 1, 2]]), m, uv=np.zeros((3, 2)))
    with pytest.raises(ValueError, match="a texture is a diffuse albedo map"):
        gp.Material("shiny", "mirror", texture=img)
    # OBJ + MTL with map_Kd
    mesh = trimesh.Trimesh(
        v,
        [[0, 1, 2], [0, 2, 3]],
        visual=trimesh.visual.TextureVisuals(uv=uv, image=Image.fromarray(img)),
        process=False,
    )
    mesh.export(tmp_path / "quad.obj")
    obj = gp.load_scene(tmp_path / "quad.obj", lights=[])
    (tex,) = obj.textures.values()
    np.testing.assert_allclose(tex, m.texture, rtol=1e-6)


@pytest.mark.parametrize("script", ["textured_gltf.py", "code_scene.py"])
def test_the_documented_examples_run(script, tmp_path, monkeypatch):
    """docs/api.md shows these scripts and the images the docs build renders from them; here
    they run at a tiny size (the renderer's `render` wrapped), so that they never rot."""
    import runpy

    from support.paths import ROOT

    real = gp.render

    def small(scene, **kw):
        kw.update(spp=1, max_depth=1, resolution=(24, 18), threads=1)
        return real(scene, **kw)

    monkeypatch.setattr(gp, "render", small)
    monkeypatch.chdir(tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", gp.SceneWarning)  # the defaults' note
        runpy.run_path(str(ROOT / "docs" / "examples" / script), run_name="__main__")
    assert (tmp_path / script.replace(".py", ".png")).exists()
