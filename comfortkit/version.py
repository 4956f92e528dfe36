"""The installed distribution's version: ``pyproject.toml`` is its one source, read back from the package metadata.

Read on first use (``importlib.metadata`` scans the installed distributions: about 0.1 s), not at import, so
``comfort --help`` and ``import comfortkit`` do not wait for it.
"""

from functools import cache


@cache
def package_version() -> str:
    """comfortkit's version, as installed (``0+unknown`` in a source tree that was never installed)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("comfortkit")
    except PackageNotFoundError:
        return "0+unknown"
