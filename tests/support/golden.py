"""Fixed-seed golden renders: the images a pure refactor must leave bit for bit unchanged.

`CONFIGS` covers every estimator path (both modes, light and hemisphere sampling, -o 0, MIS,
every RR rule, delta and microfacet BSDFs, point and environment lights, thin lens, adaptive
stopping, AOVs, a -p region, the recursive integrator).

Bits depend on the CPU: the very same commit renders differently (by about 1e-6) on this AVX2
machine and on the machine the first goldens were made on; NumPy's float32 ``sin``/``exp``/``log``
and Embree dispatch on the instruction set (that machine's CPU was not recorded: we take it for
AVX-512, the likeliest reading). So there is one golden file per instruction-set family,
``tests/data/golden-<platform_key()>.npz``: the AVX-512 file holds the images rendered at commit
bf91d55 (before the architecture step), the AVX2 one the same
configurations rendered on an AVX2 machine at 6b543e4, whose images the AVX-512 file had
checked bit for bit. The AOVs of ``cs184_lens_region_aovs`` were redefined later (normal and
depth averaged over the samples that hit, a coverage channel, albedo for every BSDF): the AVX2
file holds the new ones, the AVX-512 file only that configuration's image and counts. The
``sobol_*`` configurations came with the Sobol' sampler and are in the AVX2 file only (a family
whose file lacks a configuration compares it to another family's at 1e-5); every other
configuration pins the independent sampler, whose bits did not change. The three ``recursive``
configurations were regenerated in the AVX2 file when the recursion began to call the wavefront's
shared estimator terms (batched arithmetic: the last bits moved, by at most 1.1e-5 relative; every
wavefront image stayed bit-identical), and dropped from the AVX-512 file, which now compares them
to the AVX2 file's at 1e-5. So were ``physical_microfacet_mis`` and ``physical_envmap_mis`` when the
geometric normal began to decide the side of a surface in physical mode (issue 28: 51 of 4800
values each, at the smooth spheres' silhouettes).
``sobol_cs184_hemisphere_adaptive`` was regenerated when adaptive sampling under Sobol' began to
test on 8 replicates per pixel (`gi_pathtracer.replicates`; issue 30): a deliberate change of that
image only.
Regenerate a file only for a deliberate change of the images, on a machine of its family::

    python -m support.golden --write   (from tests/)
"""

from __future__ import annotations

import sys

import numpy as np

from .paths import SCENES, TESTS

GOLDEN_DIR = TESTS / "data"


def platform_key() -> str:
    """The instruction-set family whose float results a golden file holds, e.g. ``x86_64-avx2``."""
    import platform

    features = np._core._multiarray_umath.__cpu_features__
    isa = "avx512" if features.get("AVX512_SKX") else "avx2" if features.get("AVX2") else "baseline"
    return f"{platform.machine()}-{isa}"


def golden_path(key: str | None = None):
    return GOLDEN_DIR / f"golden-{key or platform_key()}.npz"


GOLDEN = golden_path()

SMALL = dict(resolution=(48, 36), seed=3, threads=2, sampler="independent")
CONFIGS: dict[str, tuple[str, dict]] = {
    "cs184_importance": ("cbox_spheres.dae", dict(spp=8, light_samples=4, max_depth=5)),
    "cs184_adaptive": ("cbox_spheres.dae", dict(spp=32, light_samples=1, max_depth=3, adaptive=(8, 0.05))),
    "cs184_hemisphere": ("cbox_spheres.dae", dict(spp=8, light_samples=2, max_depth=3, hemisphere=True)),
    "cs184_o0": ("cbox_spheres.dae", dict(spp=8, max_depth=3, accumulate=False)),
    "cs184_rr_cs184": ("cbox_mesh.dae", dict(spp=8, max_depth=6, rr="cs184")),
    "cs184_rr_auto": ("cbox_mesh.dae", dict(spp=8, max_depth=6, rr="auto")),
    "cs184_point": ("cbox_point.dae", dict(spp=8, max_depth=4)),
    "cs184_mirror_glass": ("cbox_mirror_glass.dae", dict(spp=8, max_depth=6)),
    "cs184_microfacet": ("cbox_microfacet.dae", dict(spp=8, max_depth=4, light_samples=2)),
    "cs184_lens_region_aovs": (
        "cbox_spheres.dae",
        dict(
            spp=8,
            max_depth=3,
            lens_radius=0.05,
            focal_distance=4.5,
            region=(8, 4, 24, 20),
            aovs=("albedo", "normal", "depth", "coverage"),
        ),
    ),
    "physical_mis": ("cbox_spheres.dae", dict(spp=8, max_depth=5, mode="physical", mis=True)),
    "physical_hemisphere": ("cbox_mesh.dae", dict(spp=8, max_depth=4, mode="physical", hemisphere=True)),
    "physical_point": ("cbox_point.dae", dict(spp=8, max_depth=4, mode="physical")),
    "physical_mirror_glass_mis": (
        "cbox_mirror_glass.dae",
        dict(spp=8, max_depth=6, mode="physical", mis=True),
    ),
    "physical_microfacet_mis": ("cbox_microfacet.dae", dict(spp=8, max_depth=4, mode="physical", mis=True)),
    "physical_envmap_mis": (
        "cbox_microfacet.dae",
        dict(spp=8, max_depth=3, mode="physical", mis=True, envmap="sky"),
    ),
    "cs184_envmap": ("cbox_spheres.dae", dict(spp=8, max_depth=3, envmap="sky")),
    "physical_emissive_sphere_mis": (
        "cbox_spheres.dae",
        dict(spp=8, max_depth=4, mode="physical", mis=True, light_samples=2, emissive_sphere=True),
    ),
    "cs184_emissive_sphere_H": (
        "cbox_spheres.dae",
        dict(spp=8, max_depth=3, hemisphere=True, emissive_sphere=True),
    ),
    "recursive_cs184": (
        "cbox_mirror_glass.dae",
        dict(spp=2, max_depth=4, integrator="recursive", resolution=(12, 9), light_samples=2),
    ),
    "recursive_physical_mis": (
        "cbox_microfacet.dae",
        dict(spp=2, max_depth=4, integrator="recursive", resolution=(12, 9), mode="physical", mis=True),
    ),
    # the Sobol' sampler (added later: the AVX2 file only; other families compare at 1e-5)
    "sobol_cs184_importance": (
        "cbox_spheres.dae",
        dict(spp=8, light_samples=4, max_depth=5, sampler="sobol"),
    ),
    "sobol_cs184_hemisphere_adaptive": (
        "cbox_spheres.dae",
        dict(spp=32, light_samples=2, max_depth=3, hemisphere=True, adaptive=(8, 0.05), sampler="sobol"),
    ),
    "sobol_physical_mirror_glass_mis": (
        "cbox_mirror_glass.dae",
        dict(spp=8, max_depth=6, mode="physical", mis=True, sampler="sobol"),
    ),
    "sobol_recursive_physical_mis": (
        "cbox_microfacet.dae",
        dict(
            spp=2,
            max_depth=4,
            integrator="recursive",
            resolution=(12, 9),
            mode="physical",
            mis=True,
            light_samples=2,
            sampler="sobol",
        ),
    ),
}


def sky_map():
    """A small deterministic environment map with a bright spot (for the env-map configs)."""
    from gi_pathtracer.lights.environment import EnvironmentMap

    h, w = 16, 32
    y, x = np.mgrid[0:h, 0:w].astype(np.float32)
    img = np.stack([0.2 + 0.1 * np.sin(x / 3), 0.3 + 0.2 * (y / h), 0.5 - 0.3 * (y / h)], axis=2)
    img[3:5, 20:23] = (40, 35, 30)
    return EnvironmentMap(img.astype(np.float32), "golden-sky")


def with_emissive_sphere(scene):
    """`scene` with its first sphere's material made a diffuse emitter (an emissive primitive that
    physical mode samples as a MESH light)."""
    from gi_pathtracer.scene.model import Material, MaterialTable

    mats = [scene.materials.material(i) for i in range(len(scene.materials))]
    mats.append(Material("glow", reflectance=(0.5, 0.5, 0.5), emission=(2.0, 1.5, 1.0)))
    sphere_material = scene.sphere_material.copy()
    sphere_material[0] = len(mats) - 1
    return scene.replace(materials=MaterialTable.from_materials(mats), sphere_material=sphere_material)


def render_config(name: str) -> dict[str, np.ndarray]:
    """The image (and AOVs) of one golden configuration."""
    import gi_pathtracer as gp

    scene_file, kw = CONFIGS[name]
    kw = {**SMALL, **kw}
    if kw.get("envmap") == "sky":
        kw["envmap"] = sky_map()
    scene = gp.load_scene(SCENES / scene_file)
    if kw.pop("emissive_sphere", False):
        scene = with_emissive_sphere(scene)
    result = gp.render(scene, **kw)
    out = {f"{name}/image": result.image, f"{name}/counts": result.counts}
    for k, v in result.aovs.items():
        out[f"{name}/{k}"] = v
    return out


def main() -> None:
    if "--write" not in sys.argv:
        sys.exit(
            f"usage (from tests/): python -m support.golden --write [NAME ...]  (regenerates {GOLDEN.name})"
        )
    names = [a for a in sys.argv[1:] if a != "--write"] or list(CONFIGS)
    arrays = {}
    if names != list(CONFIGS) and GOLDEN.exists():
        with np.load(GOLDEN) as z:
            arrays = {k: z[k] for k in z.files if k.split("/")[0] not in names}
    for name in names:
        arrays.update(render_config(name))
        print(name, float(arrays[f"{name}/image"].mean()))
    GOLDEN.parent.mkdir(exist_ok=True)
    np.savez_compressed(GOLDEN, **arrays)
    print(f"wrote {GOLDEN} ({GOLDEN.stat().st_size} bytes)")


if __name__ == "__main__":
    main()
