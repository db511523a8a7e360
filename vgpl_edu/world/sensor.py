"""A different camera: a shifted palette and sensor noise on rendered RGB views.

The stand-in for chapter 2's real-robot experiment (Table 2.2): the same scene seen through
a camera whose colours are off (hue rotated, saturation and brightness changed) and whose
pixels are noisy, which neither the detector nor the policy saw in training. It post-processes
the camera's RGB output, so the renderer itself is untouched:

    shifted = SensorShift(seed=0)(rgb)  # (..., H, W, 3) uint8 -> the same shape, uint8

The noise is drawn once per call from `seed`, so the same images give the same result.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class SensorShift:
    """Palette shift + Gaussian pixel noise, applied to uint8 RGB images."""

    hue_deg: float = 40.0  # hue rotation in degrees (OpenCV's hue wheel, 0-360)
    saturation: float = 0.7  # saturation gain
    brightness: float = 0.85  # value (brightness) gain
    noise_std: float = 10.0  # std of the Gaussian pixel noise, in 0-255 intensity units
    seed: int = 0  # seed of the noise

    def __post_init__(self) -> None:
        for name in ("saturation", "brightness"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive; got {getattr(self, name)}")
        if self.noise_std < 0:
            raise ValueError(f"noise_std must be >= 0; got {self.noise_std}")

    def __call__(self, rgb: np.ndarray) -> np.ndarray:
        rgb = np.asarray(rgb)
        if rgb.dtype != np.uint8 or rgb.ndim < 3 or rgb.shape[-1] != 3:
            raise ValueError(f"rgb must be uint8 images (..., H, W, 3); got {rgb.dtype} {rgb.shape}")
        shape = rgb.shape
        flat = np.ascontiguousarray(rgb.reshape(-1, shape[-2], 3))  # images side by side: one cv2 call
        hsv = cv2.cvtColor(flat, cv2.COLOR_RGB2HSV_FULL).astype(np.float32)  # hue in 0-255 = 0-360 deg
        hsv[..., 0] = (hsv[..., 0] + self.hue_deg * 256.0 / 360.0) % 256.0
        hsv[..., 1] *= self.saturation
        hsv[..., 2] *= self.brightness
        out = cv2.cvtColor(np.clip(hsv, 0, 255).astype(np.uint8), cv2.COLOR_HSV2RGB_FULL).astype(np.float32)
        if self.noise_std > 0:
            out += np.random.default_rng(self.seed).normal(0.0, self.noise_std, out.shape).astype(np.float32)
        return np.clip(np.rint(out), 0, 255).astype(np.uint8).reshape(shape)
