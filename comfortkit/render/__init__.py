"""Image operations only: horizontal image translation with floating windows (hit.py), anaglyphs (anaglyph.py) and
the frame loop (rerender.py); the repositioning they serve is orchestrated by ``comfortkit.reposition``."""
