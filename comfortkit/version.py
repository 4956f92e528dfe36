"""The installed distribution's version: ``pyproject.toml`` is its one source, read back from the package metadata."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("comfortkit")
except PackageNotFoundError:  # a source tree that was never installed
    __version__ = "0+unknown"
