"""``comfort analyze`` in stages: the settings, one decode pass (frame_pass.py) with adaptive sampling, the cut
detector and the shots, the frame table of every per-frame statistic, the cache, the shot scores and QC verdicts
(run.py), and the ways to spread a film over processes (segments.py), a cluster (cluster.py) or many titles
(catalogue.py)."""
