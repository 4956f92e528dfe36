"""``comfort reposition``: the recipe, the ZDP trajectory (zdp.py), the per-shot eye corrections and the run that
analyses, plans and renders (run.py). The picture operations themselves are ``comfortkit.render``."""
