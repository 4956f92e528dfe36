"""Reports of an analysis: tables (CSV, JSON) and pictures (PNG)."""
