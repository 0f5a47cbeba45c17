"""Participating media: homogeneous and heterogeneous, with their MediumInteraction.

A medium is attached as a shape's ``interior``/``exterior`` and to the sensor, with ``null``,
``dielectric``, ``roughdielectric``, ``thindielectric`` or any BSDF as its boundary; a medium
attached to nothing is refused (no ray could enter it: pbr.scene.scene).
"""
