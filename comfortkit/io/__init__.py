"""Reading stereo inputs: video (video.py) and still pairs with ground truth (pairs.py)."""
