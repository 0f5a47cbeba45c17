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
