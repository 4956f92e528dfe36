"""The ``comfort`` command: the typer app (app.py), one file per command, their shared options and the console."""
