"""``gi_refraction``: CS184's pure refraction BSDF as a Mitsuba 3 plugin (written with Dr.Jit,
so it runs in scalar and JIT variants).

All light goes through the interface along Snell's direction, tinted by ``transmittance`` and,
for radiance, scaled by ``(n_out / n_in)^2`` (as our physical mode does); total internal
reflection gives no sample. Mitsuba's ``dielectric`` would send the Fresnel share back instead.
"""

from __future__ import annotations

_REGISTERED: set[str] = set()


def register() -> None:
    """Register the plugin for Mitsuba's current variant (once per variant)."""
    import drjit as dr
    import mitsuba as mi

    variant = mi.variant()
    if variant in _REGISTERED:
        return

    class RefractionBSDF(mi.BSDF):
        def __init__(self, props):
            mi.BSDF.__init__(self, props)
            self.eta = float(props.get("ior", 1.5))
            self.transmittance = mi.Color3f(props.get("transmittance", [1.0, 1.0, 1.0]))
            flags = mi.BSDFFlags.DeltaTransmission | mi.BSDFFlags.FrontSide | mi.BSDFFlags.BackSide
            self.m_components = [flags]
            self.m_flags = flags

        def sample(self, ctx, si, sample1, sample2, active=True):
            cos_theta_i = mi.Frame3f.cos_theta(si.wi)
            r_i, cos_theta_t, eta_it, eta_ti = mi.fresnel(cos_theta_i, self.eta)
            bs = mi.BSDFSample3f()
            bs.wo = mi.refract(si.wi, cos_theta_t, eta_ti)
            bs.pdf = 1.0
            bs.eta = eta_it
            bs.sampled_component = mi.UInt32(0)
            bs.sampled_type = mi.UInt32(+mi.BSDFFlags.DeltaTransmission)
            value = mi.Color3f(self.transmittance)
            if ctx.mode == mi.TransportMode.Radiance:
                value = value * dr.square(eta_ti)
            ok = active & (r_i < 1)  # total internal reflection: no sample
            return bs, dr.select(ok, value, mi.Color3f(0))

        def eval(self, ctx, si, wo, active=True):
            return mi.Color3f(0)  # a delta lobe is never hit by chance

        def pdf(self, ctx, si, wo, active=True):
            return mi.Float(0)

        def eval_pdf(self, ctx, si, wo, active=True):
            return mi.Color3f(0), mi.Float(0)

        def to_string(self):
            return f"gi_refraction[eta={self.eta}]"

    mi.register_bsdf("gi_refraction", lambda props: RefractionBSDF(props))
    _REGISTERED.add(variant)
