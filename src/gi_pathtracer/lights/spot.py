"""Spot light. CS184 parses it but it emits nothing (spec 2.4); physical mode makes it a point
light of intensity ``color cos(alpha)^falloff_exponent / dist^2`` inside the cone of full angle
`falloff_angle` (degrees) around its axis, zero outside."""

from __future__ import annotations

import math

import numpy as np

from ..vec import norm
from .base import Emitter


class SpotEmitter(Emitter):
    @property
    def emits(self) -> bool:
        return self.mode.spot_emits

    def bounds(self) -> tuple[np.ndarray, float]:
        return self.light.position.astype(np.float64), 0.0

    def sample_L(self, p: np.ndarray, u: np.ndarray):
        light = self.light
        d = light.position.astype(np.float32) - p
        dist = norm(d).astype(np.float32)
        wi = (d / np.maximum(dist, np.float32(1e-30))[:, None]).astype(np.float32)
        k = p.shape[0]
        if not self.mode.spot_emits:
            return np.zeros((k, 3), np.float32), wi, dist, np.ones(k, np.float32)
        cos_axis = -(wi @ light.direction.astype(np.float32))
        inside = cos_axis >= math.cos(math.radians(min(light.falloff_angle, 360.0) / 2))
        scale = np.where(inside, np.power(np.maximum(cos_axis, 0), light.falloff_exponent), 0) / (dist * dist)
        return (light.color[None] * scale[:, None]).astype(np.float32), wi, dist, np.ones(k, np.float32)
