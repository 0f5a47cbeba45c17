"""Integrators: estimators of the radiance the sensor's rays carry (integrators/base.py).

Differences from Mitsuba:

- Every integrator takes ``emitter_sampler`` (pbr only: Mitsuba refuses the name):
  ``uniform`` (Mitsuba's choice, ∝ ``sampling_weight``), ``power`` (pbrt-v4's
  PowerLightSampler) or ``bvh`` (pbrt-v4's light BVH, Conty Estevez and Kulla 2018,
  importance from power, bounds and normal cone at the shading point); both of the latter
  treat each triangle of an emissive mesh as a light of its own, scale powers by
  ``sampling_weight`` and choose infinite lights apart, with probability n_inf / (n_inf + 1);
  default ``auto``: ``bvh`` for more than 8 emitters, else ``uniform``, so that small scenes
  sample as Mitsuba does (pbr/emitters/light_sampler.py).
"""
