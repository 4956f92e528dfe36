"""The font comfortkit draws text in: DejaVu Sans, which matplotlib ships (Bitstream Vera licence: free to use and
embed) and draws its own text in."""

from __future__ import annotations

from pathlib import Path


def dejavu_sans(bold: bool = False) -> Path:
    """The TrueType file of DejaVu Sans (bold with ``bold``) in matplotlib's data folder."""
    import matplotlib

    name = "DejaVuSans-Bold.ttf" if bold else "DejaVuSans.ttf"
    return Path(matplotlib.get_data_path()) / "fonts" / "ttf" / name
