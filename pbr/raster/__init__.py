"""pbr.raster: a Dr.Jit rasterizer of pbr scenes (the pipeline that path tracing replaced).

    img = pbr.raster.render(scene, msaa=4, shading="phong", shadows=True)

Modules, one per stage: geometry (meshes; spheres and disks tessellated), transforms (view,
projection, near-plane clip, divide, viewport), setup (edge functions, top-left rule),
coverage (triangle × pixel lanes into the z-buffer), zbuffer, msaa, interpolate
(perspective-correct barycentrics), shading (flat, Gouraud, Phong; Blinn–Phong), mipmap,
shadowmap, pipeline (rasterize, render).
"""
from .pipeline import RasterFrame, rasterize, render
from .shadowmap import ShadowSettings

__all__ = ["RasterFrame", "ShadowSettings", "rasterize", "render"]
