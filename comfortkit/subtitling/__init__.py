"""Subtitles placed in depth: cues read from SRT, WebVTT, ASS/SSA, TTML/IMSC or D-Cinema XML (with the depth they may
carry, or a Blu-ray 3D offset file's), the picture's front-most disparity measured in each cue's box over every frame
of the cue, a depth chosen (or the given one checked) and written as IMSC 1.1, SMPTE ST 428-7 and a 3D-plane file."""
