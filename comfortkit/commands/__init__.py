"""CLI commands, one per file; ``comfortkit.cli`` registers them on the ``comfort`` app."""
