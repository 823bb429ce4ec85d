"""The statistics of `gi-check`: a student's image against a reference of the same settings.

Both images are brought into the space the student's file can express: for a CS184 PNG that is
8-bit codes, so the reference is tone-mapped and decoded exactly as the student's codes are
(`to_code_space`); clipping and quantisation then act on both sides alike. The test statistic is
the per-pixel residual ``d = student - reference`` (luminance): the scene's structure cancels, so
the residual's scatter measures the noise of *both* renders, whatever the student's random
numbers, roulette or sample counts were. Pixels are independent, so a block's (or a region's)
mean residual over its standard error is a t statistic; the blocks and regions together are one
family, thresholded with Sidak's correction at `stats.FAMILY_ALPHA`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import stats
from ..output import cs184_tonemap
from ..sampling import illum

#: Radiance at which CS184's PNG saturates: (L sqrt 2)^(1/2.2) = 1.
CLIP = 1 / math.sqrt(2)
#: Course reference images carry a watermark in these bottom rows x left columns (spec 5.11).
WATERMARK = (5, 48)


def code_radiance(codes: np.ndarray) -> np.ndarray:
    """Radiance a CS184 8-bit code stands for: the middle of the radiance interval it covers
    (code 255 stands for everything from `CLIP` up, and is read as `CLIP`)."""
    c = np.asarray(codes, np.float64)
    lo = (c / 255) ** 2.2 / math.sqrt(2)
    hi = (np.minimum(c + 1, 255) / 255) ** 2.2 / math.sqrt(2)
    return np.where(c >= 255, CLIP, 0.5 * (lo + hi))


def to_code_space(radiance: np.ndarray) -> np.ndarray:
    """Radiance as a CS184 PNG would record it: tone-mapped to codes and read back."""
    return code_radiance(cs184_tonemap(radiance))


def luminance(img: np.ndarray) -> np.ndarray:
    return illum(np.asarray(img, np.float64))


def block_size(width: int, height: int) -> int:
    """Block edge in pixels: about 30 blocks across (16 px at 480 x 360, 8 px at 240 x 180)."""
    return max(2, round(width / 30))


def block_labels(width: int, height: int, b: int) -> tuple[np.ndarray, tuple[int, int]]:
    """(H, W) block index of every pixel (row-major blocks, top row first) and (rows, cols)."""
    rows, cols = -(-height // b), -(-width // b)
    y, x = np.mgrid[0:height, 0:width]
    return (y // b) * cols + (x // b), (rows, cols)


def block_means(x: np.ndarray, labels: np.ndarray, n_blocks: int, mask: np.ndarray) -> np.ndarray:
    """Mean of `x` (H, W) over the masked pixels of each block."""
    lab = labels[mask]
    n = np.bincount(lab, minlength=n_blocks)
    s = np.bincount(lab, x[mask], minlength=n_blocks)
    return np.divide(s, n, out=np.zeros(n_blocks), where=n > 0)


@dataclass
class Residual:
    """The mean residual of a set of pixels, with its standard error and two-sided p-value."""

    n: int
    mean: float  # mean residual (student - reference), radiance
    se: float
    p: float
    z: float  # signed normal-equivalent of p

    @classmethod
    def of(cls, d: np.ndarray) -> Residual:
        """The one-sample t-test of the residuals `d` (`stats.one_sample_t`)."""
        return cls(int(np.size(d)), *stats.one_sample_t(d))


@dataclass
class Region:
    """A named part of the image (named from renders independent of both images), tested as one."""

    name: str
    description: str
    test: Residual
    reference_mean: float  # mean reference luminance there (code space)

    @property
    def relative(self) -> float:
        return self.test.mean / self.reference_mean if self.reference_mean > 0 else math.inf

    @property
    def relative_se(self) -> float:
        return self.test.se / self.reference_mean if self.reference_mean > 0 else math.inf


REGION_TEXT = {
    "bright": "the brightest parts (PNG white: lamps, surfaces beside them)",
    "direct": "surfaces lit mostly directly",
    "indirect": "surfaces lit mostly indirectly",
    "black": "the black background",
}


@dataclass
class Comparison:
    """Blocks and regions of one student image against its reference."""

    block: int  # block edge (pixels)
    shape: tuple[int, int]  # blocks (rows, cols)
    blocks: list[Residual]
    regions: list[Region]
    block_region: np.ndarray  # (rows, cols) region name index into REGION_ORDER, -1 unused
    threshold_p: float  # per-comparison p below which a comparison differs (Sidak)
    family_p: float  # probability of so large a deviation anywhere if the image is right
    residual_blocks: np.ndarray = field(repr=False, default=None)  # (rows*cols,) mean residual
    residual_var: np.ndarray = field(repr=False, default=None)  # (rows*cols,) its variance
    reference_blocks: np.ndarray = field(repr=False, default=None)  # (rows*cols,) mean reference luminance
    alpha: float = stats.FAMILY_ALPHA  # the family's false-alarm probability

    @property
    def n_tests(self) -> int:
        return sum(t.n >= MIN_BLOCK for t in self.blocks) + len(self.regions)

    @property
    def differs(self) -> bool:
        return self.family_p < self.alpha

    @property
    def zmap(self) -> np.ndarray:
        """(rows, cols) signed normal-equivalent z of each block (NaN where untested)."""
        z = np.array([t.z if t.n >= MIN_BLOCK else np.nan for t in self.blocks])
        return z.reshape(self.shape)

    @property
    def z_max(self) -> float:
        zs = [abs(t.z) for t in self.blocks if t.n >= MIN_BLOCK] + [abs(r.test.z) for r in self.regions]
        return max(zs) if zs else 0.0

    @property
    def z_threshold(self) -> float:
        return stats.z_threshold(self.alpha, self.n_tests)


REGION_ORDER = ("bright", "direct", "indirect", "black")
MIN_BLOCK = 8  # pixels a block needs to be tested on its own


def region_of_blocks(
    total: np.ndarray, direct: np.ndarray, labels: np.ndarray, n_blocks: int, mask: np.ndarray
) -> np.ndarray:
    """Region index (into `REGION_ORDER`) of each block, from renders independent of both
    compared images (`total`, and `direct`: its light of exactly one bounce): bright where at
    least a quarter of the pixels saturate CS184's PNG, black where nothing is lit, else direct
    or indirect by which makes up more of the block's light. (Regions chosen from the reference
    itself would select its noise: blocks that happen to come out bright would test too dark.)"""
    sat = block_means((total.max(axis=-1) >= CLIP).astype(np.float64), labels, n_blocks, mask)
    lum = block_means(luminance(total), labels, n_blocks, mask)
    dlum = block_means(luminance(direct), labels, n_blocks, mask)
    out = np.where(dlum >= 0.5 * lum, 1, 2)
    out = np.where(lum <= 0, 3, out)
    return np.where(sat >= 0.25, 0, out)


def compare(
    student: np.ndarray,
    reference: np.ndarray,
    code_space: bool,
    regions: tuple[np.ndarray, np.ndarray],
    alpha: float = stats.FAMILY_ALPHA,
) -> Comparison:
    """Test whether `student` (H, W, 3) has the expectation of `reference` (H, W, 3, linear).

    `student` is radiance (an EXR) or, with `code_space`, already decoded PNG codes
    (`code_radiance`); `regions` are two images independent of both, the whole light and the
    direct light, that only name the regions (`region_of_blocks`).
    """
    h, w = reference.shape[:2]
    ref_q = to_code_space(reference) if code_space else np.asarray(reference, np.float64)
    d = luminance(student) - luminance(ref_q)
    mask = np.ones((h, w), bool)
    mask[h - WATERMARK[0] :, : WATERMARK[1]] = False  # course reference images' watermark
    b = block_size(w, h)
    labels, shape = block_labels(w, h, b)
    nb = shape[0] * shape[1]
    region = region_of_blocks(*regions, labels, nb, mask)

    lab, dm = labels[mask], d[mask]
    order = np.argsort(lab, kind="stable")
    bounds = np.searchsorted(lab[order], np.arange(nb + 1))
    sorted_d = dm[order]
    blocks = [Residual.of(sorted_d[bounds[i] : bounds[i + 1]]) for i in range(nb)]

    pixel_region = region[labels]
    ref_lum = luminance(ref_q)
    named = []
    for k, name in enumerate(REGION_ORDER):
        sel = mask & (pixel_region == k)
        if sel.sum() >= MIN_BLOCK:
            named.append(Region(name, REGION_TEXT[name], Residual.of(d[sel]), float(ref_lum[sel].mean())))

    tested = [t.p for t in blocks if t.n >= MIN_BLOCK] + [r.test.p for r in named]
    m = len(tested)
    mean = np.array([t.mean for t in blocks])
    var = np.array([t.se**2 if math.isfinite(t.se) else np.inf for t in blocks])
    counts = np.bincount(lab, minlength=nb)
    ref_blocks = np.bincount(lab, ref_lum[mask], nb) / np.maximum(counts, 1)
    return Comparison(
        b,
        shape,
        blocks,
        named,
        region.reshape(shape),
        stats.sidak(alpha, m),
        stats.family_p(tested),
        mean,
        var,
        ref_blocks,
        alpha,
    )


def account(c: Comparison) -> str:
    """One sentence per verdict: what differs where, and what matches."""
    if not c.differs:
        return f"consistent with the reference (max |z| {c.z_max:.1f}, threshold {c.z_threshold:.1f})"
    bad, good = [], []
    for r in c.regions:
        if r.test.p < c.threshold_p:
            if r.name == "black":
                bad.append(f"{r.description} is not black (mean {r.test.mean:+.3g})")
                continue
            word = "too bright" if r.test.mean > 0 else "too dark"
            digits = 2 if r.relative_se < 0.0005 else 1  # never "± 0.0 %"
            bad.append(
                f"{word} by {abs(r.relative):.{digits}%} ± {r.relative_se:.{digits}%} on {r.description}"
            )
        else:
            good.append(r.description)
    if not bad:
        n = sum(t.p < c.threshold_p for t in c.blocks if t.n >= MIN_BLOCK)
        bad.append(f"{n} block{'s' if n != 1 else ''} of {c.block} x {c.block} pixels differ locally")
    text = "; ".join(bad)
    if good:
        text += "; " + " and ".join(good) + " match"
    return text
