"""Benchmark scenes: XML files here, generators of their large inputs (written to results/cache)."""
