"""Plumbing every stage shares: atomic output files, stop requests that never land mid-lock, a worker thread that
keeps results in order, and process pools that stop when left early."""
