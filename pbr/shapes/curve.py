"""What Mitsuba's two curve shapes (``linearcurve``, ``bsplinecurve``) share: the curve file
format, the errors it gives, and the frame around the centre line that the u coordinate is
measured in.

Curve file (Mitsuba 3.9.1, src/shapes/linearcurve.cpp and bsplinecurve.cpp): one control
point per line, ``x y z r``; a line that is empty or holds only spaces, tabs and carriage
returns ends the current curve. Each number is parsed as C's strtof parses a prefix
(Mitsuba's fast_float-based ``string::strtof``: leading spaces and tabs, an optional ``+``,
decimal or exponent notation, ``inf``, ``nan``); text after the fourth number is ignored,
as in Mitsuba. Positions are mapped by ``to_world``; radii are not (they are invariant to the
transformation). Lines of 1024 characters or more, unparsable or non-finite numbers, curves
with too few points and files without any point are errors, as in Mitsuba; pbr also refuses
negative radii, which Mitsuba loads silently and Embree leaves undefined.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

import drjit as dr
import numpy as np

from .. import jit as jt
from ..errors import SceneError

#: Mitsuba's line buffer is char[1025]; a line of size >= 1024 is refused.
MAX_LINE = 1024

#: fast_float::from_chars (general format) after Mitsuba's skip of spaces, tabs and one '+'.
_NUMBER = re.compile(rb"[ \t]*\+?(-?(?:(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?"
                     rb"|[iI][nN][fF](?:[iI][nN][iI][tT][yY])?|[nN][aA][nN](?:\([0-9A-Za-z_]*\))?))")


@dataclass
class CurveFile:
    """Control points of the curves of one file, in world space (float32)."""
    points: np.ndarray    # (N, 3)
    radius: np.ndarray    # (N,)
    first: np.ndarray     # (C + 1,) index of each curve's first point, then N


def _strtof(line: bytes, pos: int):
    """(float32 value, end position) of the number at pos, or (0, pos) if there is none."""
    m = _NUMBER.match(line, pos)
    if m is None:
        return np.float32(0.0), pos
    text = m.group(1).decode().lower()
    if "nan" in text:
        value = math.nan
    elif "inf" in text:
        value = -math.inf if text.startswith("-") else math.inf
    else:
        value = float(text)
    with np.errstate(over="ignore"):
        return np.float32(value), m.end()


def read_curves(path: str, to_world, min_points: int, noun: str) -> CurveFile:
    """The curves of a Mitsuba curve file; each curve has at least min_points points.

    to_world: a pbr Transform applied to the positions. noun names the shape in messages
    ("linear curve", "B-spline curve"). Errors are SceneErrors located at 'path:line'.
    """
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        raise SceneError(f"cannot read {noun} file: {e.strerror}", path) from None
    plural = noun[0].upper() + noun[1:] + "s"
    points, radius, first = [], [], []
    new_curve, first_line = True, 0

    def finish(line_no):
        if not new_curve:
            count = len(points) - first[-1]
            if 0 < count < min_points:
                raise SceneError(f"{plural} must have at least {min_points} control points; the "
                                 f"curve starting on line {first_line} has {count}",
                                 f"{path}:{line_no}")

    lines = data.split(b"\n")
    if lines and lines[-1] == b"":
        lines.pop()                      # the newline that ends the last line
    m = to_world.matrix
    for k, raw in enumerate(lines, start=1):
        where = f"{path}:{k}"
        if len(raw) >= MAX_LINE:
            raise SceneError(f"file contains an excessively long line ({len(raw)} characters)", where)
        text = raw.split(b"\0", 1)[0]
        if text.strip(b" \t\r") == b"":
            finish(k - 1)
            new_curve = True
            continue
        if new_curve:
            first.append(len(points))
            first_line, new_curve = k, False
        pos = len(text) - len(text.lstrip(b" \t\r"))
        values, parse_error = [], False
        for _ in range(4):
            v, end = _strtof(text, pos)
            parse_error |= end == pos
            values.append(v)
            pos = end
        shown = text.decode(errors="replace").strip()
        p = np.array(values[:3], np.float64)
        with np.errstate(invalid="ignore", over="ignore"):
            p = (m[:3, :3] @ p + m[:3, 3]).astype(np.float32)
        if not np.all(np.isfinite(p)):
            raise SceneError(f"control point contains invalid position data (line: {shown!r})", where)
        if not np.isfinite(values[3]):
            raise SceneError(f"control point contains invalid radius data (line: {shown!r})", where)
        if parse_error:
            raise SceneError(f"could not parse line {shown!r}: expected four numbers 'x y z radius'", where)
        if values[3] < 0:
            raise SceneError(f"control point has a negative radius {float(values[3])} (line: {shown!r})", where)
        points.append(p)
        radius.append(values[3])
    if not first:
        raise SceneError(f"empty {noun} file: no control points were read", path)
    finish(len(lines))
    return CurveFile(np.array(points, np.float32).reshape(-1, 3), np.array(radius, np.float32),
                     np.array(first + [len(points)], np.int64))


def load_curves(props, min_points: int, noun: str):
    """(CurveFile, to_world) of a curve shape's ``filename`` and ``to_world``; file errors are
    raised at the shape's element, naming the file and line."""
    path = props.get_path("filename")
    to_world = props.get_transform("to_world")
    try:
        return read_curves(path, to_world, min_points, noun), to_world
    except SceneError as e:
        props.error(f"{e.location}: {e.detail}")


def refuse_emitter(shape, props, noun: str):
    """Mitsuba 3.9.1 gives curves no surface_area or sample_position: an area emitter on one
    loads but fails at its first use. pbr refuses it when the scene is loaded."""
    if shape.emitter is not None:
        props.error(f"a {noun} cannot be an area emitter: Mitsuba 3.9.1 implements no area "
                    f"sampling for curves (Shape::surface_area(): not implemented)")
    if shape.sensor is not None:
        props.error(f"a {noun} cannot carry a sensor: Mitsuba 3.9.1 implements no area "
                    f"sampling for curves")


def local_frame(t):
    """(v_rot, v_rad) around the unit tangent t, as Mitsuba's curves: v_rot is the guide
    z = (0, 0, 1) made orthogonal to t ((0, 1, 0) where t = ±z), v_rad = v_rot × t."""
    guide = jt.Array3f(0.0, 0.0, 1.0)
    v_rot = dr.normalize(guide - t * dr.dot(t, guide))
    singular = dr.abs(dr.dot(guide, t)) == 1.0
    v_rot = dr.select(singular, jt.Array3f(0.0, 1.0, 0.0), v_rot)
    return v_rot, dr.cross(v_rot, t)


def around(rad, v_rot, v_rad):
    """u in [0, 1): the angle of the radial direction rad about the centre line, measured from
    v_rad towards v_rot, over 2π."""
    rad = dr.normalize(rad)
    u = dr.atan2(dr.dot(v_rot, rad), dr.dot(v_rad, rad))
    u = dr.select(u < 0, u + 2 * math.pi, u)
    return u * (0.5 / math.pi)
