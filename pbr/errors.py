"""The error a bad scene description raises."""
from __future__ import annotations


class SceneError(ValueError):
    """A scene file or dict that cannot be loaded.

    ``location`` names the file and line (or the dict key path) and the element;
    ``detail`` says what is wrong, quoting the offending value. ``str()`` gives both.
    """

    def __init__(self, detail: str, location: str = ""):
        self.detail = detail
        self.location = location
        super().__init__(f"{location}: {detail}" if location else detail)


class ParameterError(ValueError):
    """A scene parameter (pbr.traverse) that cannot take the value given: a wrong type or
    shape, a NaN, a value outside the plugin's domain. ``key`` names the parameter."""

    def __init__(self, key: str, detail: str):
        self.key = key
        self.detail = detail
        super().__init__(f"scene parameter '{key}': {detail}")


class UnknownParameterError(ParameterError, KeyError):
    """A key that the scene's parameters (pbr.traverse) do not have."""

    def __str__(self):
        return ValueError.__str__(self)
