"""Scene-format versions of XML files, and the upgrade of files older than 2.0.0.

As Mitsuba 3.9.1 (include/mitsuba/core/util.h ``Version``, src/core/parser.cpp
``upgrade_from_v1``, ``transform_upgrade``):

* A version is the string split at spaces and periods (empty parts dropped) into
  exactly three parts, each read as C's ``strtoul`` reads it: leading white space, an
  optional sign, then decimal digits; what follows the digits is ignored, a negative
  number wraps modulo 2⁶⁴, and the result is stored in 32 bits. So "3.0.0", "3 0 0" and
  "3.0.0rc1" are 3.0.0; "3", "3.1", "3.0.0.0" and "three" are errors.
* Each object is upgraded by the version of the file that declares it (an included
  file keeps its own). Below 2.0.0 its parameter names go from camelCase to snake_case
  (``toWorld`` → ``to_world``, ``intIOR`` → ``int_ior``); a ``diffuse`` BSDF's
  ``diffuse_reflectance`` becomes ``reflectance``; and ``uoffset``, ``voffset``,
  ``uscale``, ``vscale`` become ``to_uv`` = scale(uscale, vscale, 1) · translate(uoffset,
  voffset, 0). A rename whose new name is already taken is skipped, as Mitsuba skips it.
  Versions 2.0.0 and later are read as written.
"""
from __future__ import annotations

import re
from typing import NamedTuple

from ..errors import SceneError
from .properties import Entry, SceneNode
from .transform import Transform

_STRTOUL = re.compile(r"[ \t\n\v\f\r]*([+-]?)([0-9]+)")
_ULONG_MAX = (1 << 64) - 1


class Version(NamedTuple):
    major: int
    minor: int
    patch: int

    def __str__(self) -> str:
        return f"{self.major}.{self.minor}.{self.patch}"


#: Files older than this get ``upgrade_from_v1``.
V2 = Version(2, 0, 0)


def parse_version(text: str) -> Version:
    """Mitsuba's ``util::Version(text)``; ValueError where Mitsuba throws."""
    parts = [p for p in re.split(r"[ .]", text) if p]
    if len(parts) != 3:
        raise ValueError("a version number has three period-separated parts")
    return Version(*(_strtoul(p) for p in parts))


def _strtoul(text: str) -> int:
    """``std::stoul(text)`` stored in an ``unsigned int``."""
    m = _STRTOUL.match(text)
    if m is None:
        raise ValueError(f"'{text}' is not a number")
    value = int(m.group(2))
    if value > _ULONG_MAX:
        raise ValueError(f"'{text}' is out of range")
    if m.group(1) == "-":
        value = -value & _ULONG_MAX
    return value & 0xFFFFFFFF


def camel_to_snake(name: str) -> str:
    """Mitsuba's ``camel_to_underscore_case``: an upper-case letter after a lower-case
    one starts a new word, and the run of upper-case letters that begins there is
    lower-cased ('intIOR' → 'int_ior', 'centerPOINTxYZ' → 'center_pointx_yz')."""
    out, i, n = [], 0, len(name)
    while i < n:
        c = name[i]
        if i > 0 and name[i - 1].isascii() and name[i - 1].islower() and c.isascii() and c.isupper():
            out.append("_" + c.lower())
            while i + 1 < n and name[i + 1].isascii() and name[i + 1].isupper():
                i += 1
                out.append(name[i].lower())
        else:
            out.append(c)
        i += 1
    return "".join(out)


_UV_PARAMS = ("uoffset", "voffset", "uscale", "vscale")


def upgrade_from_v1(node: SceneNode) -> None:
    """Rewrite the parameters of ``node``, declared in a file older than 2.0.0."""
    entries = node.entries
    names = list(entries)
    for old in names:
        new = camel_to_snake(old)
        if new != old:
            _rename(entries, old, new)
    if node.plugin_type == "diffuse" and "diffuse_reflectance" in entries:
        _rename(entries, "diffuse_reflectance", "reflectance")

    given = [k for k in _UV_PARAMS if k in entries]
    if not given:
        return
    value = {"uoffset": 0.0, "voffset": 0.0, "uscale": 1.0, "vscale": 1.0}
    for k in given:
        e = entries.pop(k)
        if e.kind not in ("float", "integer"):
            raise SceneError(f"'{k}' must be a number (upgraded to 'to_uv' in files older than "
                             f"2.0.0)", f"{e.location} in {node.element}")
        value[k] = float(e.value)
    where = f"{node.location}: to_uv made from {', '.join(given)} (file version < 2.0.0)"
    if "to_uv" in entries:
        raise SceneError(f"'to_uv' is given along with {', '.join(given)}, which the upgrade of "
                         f"files older than 2.0.0 turns into 'to_uv'", where)
    node.entries["to_uv"] = Entry("transform", _uv_transform(value, where), where)


def _uv_transform(v: dict[str, float], where: str) -> Transform:
    """scale(uscale, vscale, 1) · translate(uoffset, voffset, 0)."""
    try:
        return (Transform.scale([v["uscale"], v["vscale"], 1.0])
                @ Transform.translate([v["uoffset"], v["voffset"], 0.0]))
    except ValueError as e:                       # a zero scale: singular, as <scale value="0">
        raise SceneError(str(e), where) from None


def _rename(entries: dict[str, Entry], old: str, new: str) -> None:
    """Rename in place, keeping the order (children are listed in document order)."""
    if new in entries:
        return
    items = [(new if k == old else k, e) for k, e in entries.items()]
    entries.clear()
    entries.update(items)
