"""Reports of an analysis: tables (CSV, JSON), pictures (PNG), the HTML page and the editor's files."""

SHEETS = ("flagged", "all", "none")
"""Which shots get a full sheet (``--sheets``): those with a warn/fail verdict, every shot, or none."""
