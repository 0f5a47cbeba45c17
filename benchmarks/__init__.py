"""Benchmarks of pbr against Mitsuba 3: ``python -m benchmarks --help`` (or ``pbr bench``)."""
