"""Stereo QC between the eyes: geometry, colour, eye order, missing eyes and eye timing.

Pure functions over the left/right RGB views at the matching width (and the disparity map where
needed), one file per measure group; ``frame.py`` runs them on an analysed frame, ``shot.py``
pools them per shot and ``verdicts.py`` judges them against ``limits.py``.
"""
