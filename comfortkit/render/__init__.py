"""Re-rendering: horizontal image translation with floating windows (hit.py) and anaglyphs (anaglyph.py)."""
