"""Volume plugins: 3D fields (density, albedo, SGGX parameters) looked up at points in space."""
