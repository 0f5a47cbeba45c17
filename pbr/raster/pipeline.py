"""The rasterization pipeline: geometry → vertices → triangles → coverage and z-buffer → shading → resolve.

``rasterize(scene)`` runs the visibility stages and returns a RasterFrame (the z-buffer and
the triangles that reached the screen); ``render(scene, ...)`` shades and resolves it into
a pbr.image.Image. Geometry, mip pyramids and shadow maps are built once per scene and
kept (``prepare``), so that later frames only redo the per-view work.
"""
from __future__ import annotations

import weakref
from dataclasses import dataclass, field

import drjit as dr
import numpy as np

from .. import jit as jt
from ..errors import SceneError
from ..frame import Frame
from ..image import Image
from ..interaction import INVALID, SurfaceInteraction
from .mipmap import lookup_for
from .msaa import pattern as msaa_pattern
from .msaa import resolve as msaa_resolve
from .coverage import MAX_FRAGMENTS, RasterTriangles, assemble, draw
from .geometry import Geometry, collect
from .interpolate import interpolate, perspective_correct, screen_barycentrics, to_source
from .setup import gather_setup
from .shading import SHADING_MODELS, MaterialTable, blinn_phong, light_sample, supported_lights
from .shadowmap import ShadowMap, ShadowSettings
from .transforms import View, camera_view
from .zbuffer import NO_TRIANGLE, ZBuffer

_PREPARED: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


@dataclass
class Prepared:
    """Per-scene data that does not depend on the view."""
    geometry: Geometry
    mipmaps: dict = field(default_factory=dict)      # id(texture) -> MipMap
    shadow_maps: dict = field(default_factory=dict)  # (emitter index, settings) -> ShadowMap
    materials: object = None                          # shading.MaterialTable, built on first use


def prepare(scene) -> Prepared:
    p = _PREPARED.get(scene)
    if p is None:
        p = Prepared(collect(scene))
        _PREPARED[scene] = p
    return p


@dataclass
class RasterFrame:
    """The visibility of one view: per sample, the nearest raster triangle and its depth."""
    view: View
    geometry: Geometry
    triangles: RasterTriangles
    zbuffer: ZBuffer
    positions: list          # MSAA sample positions in the pixel

    @property
    def samples(self) -> int:
        return self.zbuffer.samples

    def source_triangle(self):
        """Per sample: the scene triangle seen (NO_TRIANGLE where nothing is)."""
        r = self.zbuffer.triangle()
        hit = r != NO_TRIANGLE
        src, _ = self.triangles.source_of(r, hit)
        return dr.select(hit, src, NO_TRIANGLE)

    def shape_and_prim(self):
        """Per sample: (shape index in scene.shapes, primitive index in the shape); NO_TRIANGLE on a miss."""
        t = self.source_triangle()
        hit = t != NO_TRIANGLE
        shape = dr.select(hit, dr.gather(jt.UInt32, self.geometry.tri_shape, t, hit), NO_TRIANGLE)
        prim = dr.select(hit, dr.gather(jt.UInt32, self.geometry.tri_prim, t, hit), NO_TRIANGLE)
        return shape, prim

    def depth(self):
        """Per sample: camera-space depth along the view axis (world units); inf on a miss."""
        z = self.zbuffer.z_ndc()
        return dr.select(self.zbuffer.covered(), self.view.depth(z), dr.inf)

    def pixel_sample_positions(self):
        """(x, y, sample lane index) of every sample, pixel-major."""
        W, S = self.view.width, self.samples
        i = dr.arange(jt.UInt32, W * self.view.height * S)
        pixel, k = i // S, i % S
        ox = dr.gather(jt.Float, jt.Float([p[0] for p in self.positions]), k)
        oy = dr.gather(jt.Float, jt.Float([p[1] for p in self.positions]), k)
        row = pixel // W
        return jt.Float(pixel - row * W) + ox, jt.Float(row) + oy

    def surface(self, r, x, y, active):
        """Surface point of raster triangles r seen through image points (x, y): a dict of the
        source triangle, its barycentrics b, and the interpolated world position, normal, uv."""
        s = gather_setup(self.triangles.setup, r, active)
        src, q = self.triangles.source_of(r, active)
        b = to_source(perspective_correct(s, screen_barycentrics(s, x, y)), q)
        g = self.geometry
        idx = [dr.gather(jt.UInt32, g.faces, 3 * src + k, active) for k in range(3)]
        p = [dr.gather(jt.Array3f, g.positions, i, active) for i in idx]
        return dict(triangle=src, b=b, vertices=idx, p_vertices=p, p=interpolate(p, b))


def rasterize(scene, view: View | None = None, msaa: int = 1, sensor: int = 0,
              max_fragments: int = MAX_FRAGMENTS) -> RasterFrame:
    """Visibility of ``scene`` from its sensor (or ``view``): z-buffer at ``msaa`` samples per pixel."""
    prep = prepare(scene)
    if view is None:
        view = camera_view(scene.sensors[sensor])
    positions = msaa_pattern(msaa)
    tris = assemble(prep.geometry, view)
    zbuf = ZBuffer(view.width, view.height, msaa, view.reversed_depth)
    draw(tris, zbuf, positions, view.z_range, max_fragments)
    return RasterFrame(view, prep.geometry, tris, zbuf, positions)


def _eye(view: View):
    """(camera position, unit view axis) in world space."""
    m = np.linalg.inv(view.view)
    axis = m[:3, 2] / np.linalg.norm(m[:3, 2])
    return m[:3, 3], axis


def shade(scene, frame: RasterFrame, r, x, y, shading: str = "phong", shadows=None,
          ambient=(0.0, 0.0, 0.0), textures=None):
    """Colour (jt.Spectrum) of raster triangles r seen through image points (x, y).

    ``shadows``: {light index: ShadowMap} or None; ``textures``: a callable
    (texture, si, uv derivatives, active) -> value or None (the mipmapped lookup)."""
    n = dr.width(r)
    active = dr.full(jt.Bool, True, n)
    g, tris = frame.geometry, frame.triangles
    st = gather_setup(tris.setup, r)
    src, q = tris.source_of(r)

    def bary(px, py):
        return to_source(perspective_correct(st, screen_barycentrics(st, px, py)), q)

    b = bary(x, y)
    idx = [dr.gather(jt.UInt32, g.faces, 3 * src + k) for k in range(3)]
    P = [dr.gather(jt.Array3f, g.positions, i) for i in idx]
    N = [dr.gather(jt.Array3f, g.normals, i) for i in idx]
    UV = [dr.gather(jt.Array2f, g.uvs, i) for i in idx]
    shape = dr.gather(jt.UInt32, g.tri_shape, src)
    smooth = dr.gather(jt.Bool, g.tri_smooth, src)
    has_uv = dr.gather(jt.Bool, g.tri_has_uv, src)
    flip = dr.gather(jt.Bool, g.tri_flip, src)

    p = interpolate(P, b)
    ng = dr.normalize(dr.cross(P[1] - P[0], P[2] - P[0]))
    ng = dr.select(flip, -ng, ng)
    ns = dr.select(smooth, dr.normalize(interpolate(N, b)), ng)
    # flat shading: the face normal, on the side of the vertex normals where there are any
    n_flat = dr.select(smooth & (dr.dot(ng, N[0] + N[1] + N[2]) < 0), -ng, ng)

    def uv_at(bb):
        return dr.select(has_uv, interpolate(UV, bb), jt.Array2f(bb[1], bb[2]))

    uv = uv_at(b)
    duv_dx, duv_dy = uv_at(bary(x + 1.0, y)) - uv, uv_at(bary(x, y + 1.0)) - uv

    eye, axis = _eye(frame.view)

    def to_viewer(pt):
        if frame.view.orthographic:
            return dr.zeros(jt.Array3f, n) - jt.Array3f(*axis.tolist())
        return dr.normalize(jt.Array3f(*eye.tolist()) - pt)

    v = to_viewer(p)
    table = _material_table(scene)
    # a two-sided BSDF seen from behind: shade the side that faces the viewer
    back = table.is_two_sided(shape) & (dr.dot(ns, v) < 0)
    ns, n_flat = dr.select(back, -ns, ns), dr.select(back, -n_flat, n_flat)
    N = [dr.select(back, -nk, nk) for nk in N]
    sh_frame = Frame.from_normal(ns)
    z3 = dr.zeros(jt.Array3f, n)
    prim = dr.gather(jt.UInt32, g.tri_prim, src)
    si = SurfaceInteraction(dr.norm(p - jt.Array3f(*eye.tolist())), p, ng, sh_frame, uv, z3, sh_frame.to_local(v),
                            shape, prim, jt.Array2f(b[1], b[2]), getattr(scene, "attributes", None), z3)
    si.duv_dxy = (duv_dx, duv_dy)       # the pixel's uv footprint, for bitmaps' own trilinear/ewa filters

    def lookup(tex, si_, m):
        return textures(tex, si_, (duv_dx, duv_dy), m)
    kd, ks, ex = table.eval(si, shape, active, lookup if textures is not None else None)

    L = kd * jt.Spectrum(*ambient)
    lights = supported_lights(scene)
    for light in lights:
        if shading == "gouraud":
            dif, spe = dr.zeros(jt.Spectrum, n), dr.zeros(jt.Spectrum, n)
            for k in range(3):
                nk = dr.select(smooth, dr.normalize(N[k]), n_flat)
                l, e, _ = light_sample(light, P[k])
                d_k, s_k = blinn_phong(nk, to_viewer(P[k]), l, ex)
                dif = dr.fma(e * d_k, b[k], dif)
                spe = dr.fma(e * s_k, b[k], spe)
        else:
            pt, nn = (p, ns) if shading == "phong" else ((P[0] + P[1] + P[2]) * (1.0 / 3.0), n_flat)
            l, e, _ = light_sample(light, pt)
            d_, s_ = blinn_phong(nn, to_viewer(pt), l, ex)
            dif, spe = e * d_, e * s_
        c = kd * dif + ks * spe
        if shadows is not None and light.index in shadows:
            l, _, _ = light_sample(light, p)
            c = c * shadows[light.index].visibility(p, ng, l)
        L += c

    emitted = _emission_table(scene)
    if emitted is not None:
        Le = dr.gather(jt.Spectrum, emitted, shape)
        L = dr.select(dr.dot(ns, v) > 0, L + Le, L)
    return L


def _material_table(scene):
    prep = prepare(scene)
    if prep.materials is None:
        prep.materials = MaterialTable(scene)
    return prep.materials


def _emission_table(scene):
    """Per shape: the radiance of its area light (0 without one); None when no shape emits."""
    if not any(s.emitter is not None for s in scene.shapes):
        return None
    rows = []
    for s in scene.shapes:
        if s.emitter is None:
            rows.append([0.0, 0.0, 0.0])
        elif not s.emitter.radiance.is_constant:
            raise SceneError("the rasterizer shows only a constant area-light radiance; this one is a "
                             "texture (render it with path or ptracer)", s.emitter._location)
        else:
            v = s.emitter.radiance.eval(None, True)
            rows.append([float(np.asarray(c).ravel()[0]) for c in (v[0], v[1], v[2])])
    a = np.asarray(rows, np.float32)
    return jt.Spectrum(jt.Float(a[:, 0].copy()), jt.Float(a[:, 1].copy()), jt.Float(a[:, 2].copy()))


def shadow_maps(scene, settings):
    """{light index: ShadowMap} for the scene's point, spot and directional lights (cached)."""
    prep = prepare(scene)
    out = {}
    for light in supported_lights(scene):
        key = (light.index, settings)
        if key not in prep.shadow_maps:
            prep.shadow_maps[key] = ShadowMap(light, scene, settings)
        out[light.index] = prep.shadow_maps[key]
    return out


def render(scene, msaa: int = 1, shading: str = "phong", shadows: bool = False, sensor: int = 0,
           ambient=(0.0, 0.0, 0.0), shadow_settings=None, texture_filter: str = "trilinear",
           max_fragments: int = MAX_FRAGMENTS):
    """Rasterize and shade ``scene`` from sensor ``sensor``: a pbr.image.Image (R, G, B).

    msaa: 1, 4 or 8 samples per pixel (each triangle shaded once per pixel, at its centre;
    box resolve); samples that see no surface show the environment emitter, if any.
    shading: 'flat', 'gouraud' or 'phong'. shadows: shadow maps for every
    point, spot and directional light (``shadow_settings``: a ShadowSettings).
    texture_filter: how bitmap textures are filtered ('none' keeps the bitmap's own lookup,
    or 'nearest', 'bilinear', 'trilinear', 'ewa' on their mip pyramids)."""
    if shading not in SHADING_MODELS:
        raise ValueError(f"shading must be one of {', '.join(SHADING_MODELS)}, got {shading!r}")
    maps = shadow_maps(scene, shadow_settings or ShadowSettings()) if shadows else None
    frame = rasterize(scene, msaa=msaa, sensor=sensor, max_fragments=max_fragments)
    W, H, S = frame.view.width, frame.view.height, frame.samples
    tri = frame.zbuffer.triangle()
    covered = tri != NO_TRIANGLE
    # MSAA: a pixel's samples that show the same triangle share one shading at the pixel centre
    first_of = dr.arange(jt.UInt32, W * H * S)
    if S > 1:
        k = first_of % S
        base = first_of - k
        for j in range(S - 1, -1, -1):
            same = (j < k) & (dr.gather(jt.UInt32, tri, base + j) == tri)
            first_of = dr.select(same, base + j, first_of)
    first = covered & (first_of == dr.arange(jt.UInt32, W * H * S))
    lanes = dr.compress(first)
    textures = None if texture_filter == "none" else _texture_lookup(scene, texture_filter)
    colour = dr.zeros(jt.Spectrum, W * H * S)
    if dr.width(lanes):
        pixel = lanes // S
        row = pixel // W
        x, y = jt.Float(pixel - row * W) + 0.5, jt.Float(row) + 0.5
        c = shade(scene, frame, dr.gather(jt.UInt32, tri, lanes), x, y, shading, maps, ambient, textures)
        dr.scatter(colour, c, lanes)
        dr.eval(colour)
    colour = dr.select(covered, dr.gather(jt.Spectrum, colour, first_of), background(scene, frame, sensor, ~covered))
    rgb = [msaa_resolve(colour[i], S) for i in range(3)]
    dr.eval(rgb)
    return Image(to_image(rgb, W, H), ("R", "G", "B"), metadata={"pbr_raster": f"msaa={S} shading={shading}"})


def background(scene, frame: RasterFrame, sensor: int, active):
    """Per sample: the environment's radiance along the camera ray through it (0 without one)."""
    n = frame.view.width * frame.view.height * frame.samples
    env = scene.environment
    if env is None:
        return dr.zeros(jt.Spectrum, n)
    cam = scene.sensors[sensor]
    x, y = frame.pixel_sample_positions()
    ray, _ = cam.sample_ray(jt.Array2f(x / frame.view.width, y / frame.view.height))
    z3 = dr.zeros(jt.Array3f, n)
    miss = SurfaceInteraction(dr.full(jt.Float, dr.inf, n), ray.o, z3, Frame(z3, z3, z3), dr.zeros(jt.Array2f, n),
                              z3, -ray.d, dr.full(jt.UInt32, INVALID, n), dr.zeros(jt.UInt32, n))
    return env.eval(miss, active)


def _texture_lookup(scene, filter_type):
    """The mipmapped bitmap lookup (pbr.raster.mipmap)."""
    return lookup_for(prepare(scene), filter_type)


def to_image(values: list, width: int, height: int) -> np.ndarray:
    """(H, W, C) float32 numpy image of per-pixel channel arrays."""
    return np.stack([np.asarray(v, np.float32).reshape(height, width) for v in values], -1)
