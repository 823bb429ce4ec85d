"""The camera: CS184 framing rules (scene-format.md section 3) and batched ray generation.

CS184 does not use the camera node's matrix directly. It keeps only the view *direction*, places the
camera at 1.5 x the scene bounding-box diagonal from the box centre, and first configures an
800x600 screen (widening the narrow field of view), then resizes to ``-r W H`` at a fixed focal
length in pixels. A smaller ``-r`` is therefore a centred crop, not a rescaled image. Both
rendering modes frame this way; ``camera="file"`` uses the COLLADA camera literally and
``camera="fit"`` keeps CS184's placement with a field of view showing the whole 800x600 framing;
``camera="course"`` shows CS184's 480x360 course view (the write-up's frame) at any size.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from .errors import SceneError
from .scene.model import CameraInfo, Scene
from .vec import normalize

CS184_SCREEN = (800, 600)  # the first configuration of every CS184 run (section 3.2)
COURSE_FRAME = (480, 360)  # the write-up's -r: the whole Cornell box, lamp included


@dataclass
class Camera:
    """A pinhole or thin-lens camera producing rays for pixel samples.

    Camera space is +x right, +y up, looking down -z; `c2w` has columns (right, up, back).
    Pixel (i, j) has column i and row j counted from the **bottom** (CS184's buffer order).
    """

    position: np.ndarray  # (3,) float64
    c2w: np.ndarray  # (3, 3) float64
    hfov: float  # degrees
    vfov: float  # degrees
    width: int
    height: int
    znear: float
    zfar: float
    lens_radius: float = 0.0
    focal_distance: float = 4.7

    @property
    def screen_distance(self) -> float:
        """Focal length in pixels (875 for every course scene)."""
        return self.height / (2 * math.tan(math.radians(self.vfov) / 2))

    def __repr__(self) -> str:
        p = ", ".join(f"{x:.3g}" for x in self.position)
        d = ", ".join(f"{x:.3g}" for x in -self.c2w[:, 2])
        lens = (
            f", lens radius {self.lens_radius:g} focused at {self.focal_distance:g}"
            if self.lens_radius
            else ""
        )
        return (
            f"<Camera {self.width}x{self.height} at ({p}) looking ({d}), "
            f"fov {self.hfov:.4g} x {self.vfov:.4g} deg{lens}>"
        )

    # --------------------------------------------------------------------------------------
    @classmethod
    def look_at(
        cls,
        eye,
        target,
        up=(0.0, 1.0, 0.0),
        fov: float = 50.0,
        resolution: tuple[int, int] = (800, 600),
        fov_axis: str = "x",
        znear: float = 1e-3,
        zfar: float = 1e5,
        **lens,
    ) -> Camera:
        """A pinhole (or thin-lens) camera at `eye` looking at `target`.

        Parameters
        ----------
        eye, target : 3 numbers
            Camera position and the point at the image centre (world units).
        up : 3 numbers
            The direction that appears up in the image (made orthogonal to the view).
        fov : float
            Field of view in degrees along `fov_axis` (``"x"``: across the width, as Mitsuba's
            default; ``"y"``: across the height); the other follows from the aspect ratio.
        resolution : (width, height)
            Pixels; pass the same ``resolution`` to `render`.
        znear, zfar : float
            Clip distances along the ray.
        **lens
            ``lens_radius`` and ``focal_distance`` for depth of field.

        Raises
        ------
        ValueError
            Coincident eye and target, `up` along the view, a field of view outside (0, 180).
        """
        from .scene.builder import look_at_matrix

        w, h = (int(x) for x in resolution)
        if not (w > 0 and h > 0):
            raise ValueError(f"look_at: resolution must be two positive integers, got {resolution!r}")
        if not (isinstance(fov, (int, float)) and 0 < fov < 180) or fov_axis not in ("x", "y"):
            raise ValueError(
                f"look_at: fov must be in (0, 180) degrees along 'x' or 'y', got {fov!r}, {fov_axis!r}"
            )
        m = look_at_matrix(eye, target, up)
        t = math.tan(math.radians(fov) / 2)
        th, tv = (t, t * h / w) if fov_axis == "x" else (t * w / h, t)
        hfov, vfov = math.degrees(2 * math.atan(th)), math.degrees(2 * math.atan(tv))
        return cls(m[:3, 3].copy(), m[:3, :3].copy(), hfov, vfov, w, h, znear, zfar, **lens)

    @classmethod
    def fit(cls, scene: Scene, width: int, height: int, **lens) -> Camera:
        """CS184's placement with a field of view that shows the whole 800 x 600 framing at any
        ``-r`` (``--camera fit``): the same picture as ``-r 800 600``, scaled, where CS184's own
        rule crops it; a wider or taller frame adds view at the sides or top and bottom."""
        base = cls.cs184(scene, *CS184_SCREEN, **lens)
        th, tv = math.tan(math.radians(base.hfov) / 2), math.tan(math.radians(base.vfov) / 2)
        if width * CS184_SCREEN[1] >= height * CS184_SCREEN[0]:  # wider than 4:3: keep the height
            th = tv * width / height
        else:
            tv = th * height / width
        hfov, vfov = math.degrees(2 * math.atan(th)), math.degrees(2 * math.atan(tv))
        if (width, height) == CS184_SCREEN:
            hfov, vfov = base.hfov, base.vfov
        return cls(base.position, base.c2w, hfov, vfov, width, height, base.znear, base.zfar, **lens)

    @classmethod
    def course(
        cls, scene: Scene, width: int, height: int, frame: tuple[int, int] = COURSE_FRAME, **lens
    ) -> Camera:
        """CS184's view of a `frame`-sized render (default 480 x 360, the write-up's) at `width` x
        `height` (``--camera course``): that picture scaled, where a plain ``-r`` would crop it.
        At the frame's own size it is `cs184` exactly."""
        v = cls.cs184(scene, *frame, **lens)
        return cls(v.position, v.c2w, v.hfov, v.vfov, width, height, v.znear, v.zfar, **lens)

    @classmethod
    def cs184(cls, scene: Scene, width: int, height: int, **lens) -> Camera:
        """Frame `scene` the way CS184's `pathtracer` does (sections 3.1 and 3.2)."""
        info = _require_camera(scene)
        c_dir = info.c_dir
        lo, hi = scene.bounds()
        target = (lo + hi) / 2
        r = 1.5 * float(np.linalg.norm(hi - lo))
        if r == 0:
            r = 1.0
        phi = math.acos(max(-1.0, min(1.0, float(c_dir[1]))))
        theta = math.atan2(float(c_dir[0]), float(c_dir[2]))
        if math.sin(phi) == 0:
            phi += 1e-5
        offset = r * np.array(
            [math.sin(phi) * math.sin(theta), math.cos(phi), math.sin(phi) * math.cos(theta)]
        )
        position = target + offset
        up0 = np.array([0.0, 1.0 if math.sin(phi) >= 0 else -1.0, 0.0])
        back = offset / np.linalg.norm(offset)
        right = np.cross(up0, offset)
        right /= np.linalg.norm(right)
        up = np.cross(back, right)
        up /= np.linalg.norm(up)
        c2w = np.stack([right, up, back], axis=1)
        hfov, vfov = cs184_fov(info.hfov, info.vfov, width, height)
        return cls(position, c2w, hfov, vfov, width, height, info.znear, info.zfar, **lens)

    @classmethod
    def literal(cls, scene: Scene, width: int, height: int, **lens) -> Camera:
        """The COLLADA camera as written: node position and orientation, `xfov` across the width."""
        info = _require_camera(scene)
        m3 = info.matrix[:3, :3]
        right = m3 @ np.array([1.0, 0, 0])
        up = m3 @ np.array([0, 1.0, 0])
        right /= np.linalg.norm(right)
        up = up - right * np.dot(up, right)
        up /= np.linalg.norm(up)
        back = np.cross(right, up)
        screen_dist = width / (2 * math.tan(math.radians(info.hfov) / 2))
        vfov = math.degrees(2 * math.atan(height / (2 * screen_dist)))
        return cls(
            info.position.copy(),
            np.stack([right, up, back], axis=1),
            info.hfov,
            vfov,
            width,
            height,
            info.znear,
            info.zfar,
            **lens,
        )

    @classmethod
    def from_settings_file(cls, path: str | os.PathLike, width: int, height: int, **lens) -> Camera:
        """A CS184 camera settings file (``-c``, spec section 6.2): hFov, vFov, clips, pos, c2w."""
        from .paths import read_input, shown
        from .scene.numbers import LENGTH_LIMIT, finite32

        source = shown(path)
        data = read_input(path, "camera settings file", "camera")  # regular, at most 1 MiB
        try:
            nums = [float(x) for x in data.decode("ascii").split()]
        except UnicodeDecodeError as e:
            raise SceneError(f"{source}: cannot read camera settings ({type(e).__name__})") from None
        except ValueError:
            raise SceneError(f"{source}: camera settings file holds a non-number") from None
        if len(nums) < 5 + 6 + 5 + 9:
            raise SceneError(f"{source}: camera settings file has {len(nums)} numbers, needs at least 25")
        if not all(math.isfinite(x) for x in nums[:25]):
            raise SceneError(f"{source}: camera settings file holds NaN or infinite numbers")
        hfov, vfov, _ar, znear, zfar = nums[0:5]
        pos = np.array(nums[5:8])
        c2w = np.array(nums[16:25]).reshape(3, 3)
        try:
            finite32(pos, "the camera position", LENGTH_LIMIT)
            finite32(nums[:25], "a number")
        except SceneError as e:
            raise SceneError(f"{source}: camera settings: {e}") from None
        if not (0 < hfov < 180 and 0 < vfov < 180) or not 0 <= znear < zfar:
            raise SceneError(f"{source}: invalid field of view or clip planes in camera settings")
        if not np.allclose(c2w.T @ c2w, np.eye(3), atol=1e-3):
            raise SceneError(f"{source}: the camera-to-world matrix in camera settings is not a rotation")
        if np.linalg.det(c2w) < 0:
            raise SceneError(
                f"{source}: the camera-to-world matrix in camera settings is a reflection (determinant -1), "
                "not a rotation: the image would be mirrored"
            )
        return cls(pos, c2w, hfov, vfov, width, height, znear, zfar, **lens)

    # --------------------------------------------------------------------------------------
    def generate_rays(
        self, px: np.ndarray, py: np.ndarray, jitter: np.ndarray, lens_u: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Rays through pixel samples.

        Parameters
        ----------
        px, py : (N,) int arrays
            Pixel column and row (row 0 = bottom).
        jitter : (N, 2) float array in [0, 1)
            Position inside the pixel ((0.5, 0.5) = centre, as CS184 uses for ``-s 1``).
        lens_u : (N, 2) float array, optional
            Lens sample for the thin lens (used when ``lens_radius > 0``).

        Returns
        -------
        origins, dirs : (N, 3) float32 arrays (unit directions, world space)
        """
        x = (px + jitter[:, 0]) / self.width
        y = (py + jitter[:, 1]) / self.height
        th = math.tan(math.radians(self.hfov) / 2)
        tv = math.tan(math.radians(self.vfov) / 2)
        d_cam = np.stack([(2 * x - 1) * th, (2 * y - 1) * tv, -np.ones_like(x, dtype=np.float64)], axis=1)
        n = d_cam.shape[0]
        if self.lens_radius > 0 and lens_u is not None:
            # Thin lens (section 3.4): lens point L on the disc, focus point on z = -focal_distance.
            rho = self.lens_radius * np.sqrt(lens_u[:, 0])
            psi = 2 * np.pi * lens_u[:, 1]
            lens = np.stack([rho * np.cos(psi), rho * np.sin(psi), np.zeros(n)], axis=1)
            focus = d_cam * self.focal_distance
            d_cam = focus - lens
            origins = self.position + lens @ self.c2w.T
        else:
            origins = np.broadcast_to(self.position, (n, 3))
        d = normalize(d_cam @ self.c2w.T)
        return np.ascontiguousarray(origins, np.float32), d.astype(np.float32)


def cs184_fov(hfov: float, vfov: float, width: int, height: int) -> tuple[float, float]:
    """Field of view after CS184's 800x600 configuration and the resize to `width` x `height`.

    The narrow field of view is widened to the 4:3 screen, the focal length in pixels is fixed
    there, and the final screen keeps it (section 3.2).
    """
    w0, h0 = CS184_SCREEN
    ar = w0 / h0
    th, tv = math.tan(math.radians(hfov) / 2), math.tan(math.radians(vfov) / 2)
    if th / tv < ar:
        hfov = math.degrees(2 * math.atan(tv * ar))
    elif th / tv > ar:
        vfov = math.degrees(2 * math.atan(th / ar))
    screen_dist = h0 / (2 * math.tan(math.radians(vfov) / 2))
    return (
        math.degrees(2 * math.atan(width / (2 * screen_dist))),
        math.degrees(2 * math.atan(height / (2 * screen_dist))),
    )


def _require_camera(scene: Scene) -> CameraInfo:
    if scene.camera is None:
        raise SceneError(f"{scene.source}: the scene has no camera")
    return scene.camera
