"""Sensors: cameras that turn film positions into rays."""
from .base import Sensor
from .perspective import PerspectiveCamera

__all__ = ["Sensor", "PerspectiveCamera"]
