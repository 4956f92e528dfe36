"""comfortkit: measure and fix the viewing comfort of stereoscopic 3D video."""

__version__ = "0.1.0"
