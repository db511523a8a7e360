"""vgpl_edu: a hands-on course on vision-guided policy learning.

Chapter by chapter reference implementations of the dissertation "Vision-guided Policy
Learning for Complex Tasks", on a pymunk top-down house world with a raycast camera.
"""
__version__ = "0.1.0"
