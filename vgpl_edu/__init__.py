"""vgpl_edu: a hands-on course on vision-guided policy learning.

Chapter by chapter reference implementations of the dissertation "Vision-guided Policy
Learning for Complex Tasks", on a pymunk top-down house world with a raycast camera.

`import vgpl_edu` registers the `vgpl/` environments with gymnasium (entry-point strings:
nothing heavy is imported until the first `gymnasium.make`).
"""
__version__ = "0.1.0"

from .registration import register_envs as _register_envs

_register_envs()
