"""The rasterizer's texture lookups: `bitmap` textures through their mip pyramids
(pbr.textures.mipmap), with the uv derivatives of the pixel quad."""
from __future__ import annotations

from ..textures.bitmap import Bitmap
from ..textures.mipmap import FILTERS, MipMap


def lookup_for(prep, filter_type: str):
    """A callable (texture, si, (∂uv/∂x, ∂uv/∂y), active) -> value, None for non-bitmaps."""
    if filter_type not in FILTERS:
        raise ValueError(f"texture_filter must be 'none' or one of {', '.join(FILTERS)}, got {filter_type!r}")

    def lookup(tex, si, duv, active):
        if not isinstance(tex, Bitmap):
            return None
        mm = prep.mipmaps.get(id(tex))
        if mm is None:
            mm = prep.mipmaps[id(tex)] = MipMap(tex)
        return mm.lookup(si.uv, duv[0], duv[1], filter_type, active)
    return lookup
