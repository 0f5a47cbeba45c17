"""Volume plugins: 3D fields (density, albedo, SGGX parameters) looked up at points in space.

``pbr.io.vol.write_vol`` writes gridvolume files (Mitsuba's binary ``.vol``) and
``pbr.volumes.procedural.cloud`` makes density grids.
"""
