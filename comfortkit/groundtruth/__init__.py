"""Material with exact ground truth: clips rendered from real pairs (synth.py), the ZDPShift matcher protocol
(zdpshift.py) and the QC validation matrix (qc_matrix.py)."""
