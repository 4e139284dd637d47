"""Self-supervised, online colour traversability (after Kim et al., ICRA 2006).

Two colour histograms — of pixels known to be traversable and of pixels
known not to be — learnt online with exponential forgetting. The labels
come from the robot itself: stereo's near field (flat ground is
traversable, things standing up are not) and the places the low-level host
reported a hazard (slip, bumper), which override stereo: mud looks flat to
stereo but the wheels know better. Every pixel is then classified by its
colour, also far beyond stereo range.

Colour feature: HSV quantised to 32 × 8 × 8 bins, so grass, dirt, mud, bark
and leaves fall apart while lighting changes move a pixel by a bin or two.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

H_BINS, S_BINS, V_BINS = 32, 8, 8
BINS = H_BINS * S_BINS * V_BINS


@dataclass
class ColourParams:
    forgetting: float = 0.97  # per update: old evidence fades with a half-life of ~23 frames
    prior: float = 2.0  # pseudo-counts per bin and class
    hazard_weight: float = 8.0  # a hazard label outweighs this many stereo labels
    blur_bins: bool = True


def colour_bins(rgb: np.ndarray) -> np.ndarray:
    """Bin index of every pixel (same shape as the image, without channels)."""
    hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
    h = (hsv[..., 0].astype(np.int32) * H_BINS) // 180
    s = (hsv[..., 1].astype(np.int32) * S_BINS) // 256
    v = (hsv[..., 2].astype(np.int32) * V_BINS) // 256
    return (h * S_BINS + s) * V_BINS + v


class ColourModel:
    def __init__(self, params: ColourParams | None = None) -> None:
        self.params = params or ColourParams()
        self.traversable = np.zeros(BINS)
        self.obstacle = np.zeros(BINS)
        self.updates = 0

    def update(self, ground_bins: np.ndarray, obstacle_bins: np.ndarray, hazard_bins: np.ndarray) -> None:
        p = self.params
        self.traversable *= p.forgetting
        self.obstacle *= p.forgetting
        self.traversable += np.bincount(ground_bins.reshape(-1), minlength=BINS)
        self.obstacle += np.bincount(obstacle_bins.reshape(-1), minlength=BINS)
        self.obstacle += p.hazard_weight * np.bincount(hazard_bins.reshape(-1), minlength=BINS)
        self.updates += 1

    def cost_table(self) -> np.ndarray:
        """P(not traversable | bin) for every bin."""
        p = self.params
        trav, obst = self.traversable, self.obstacle
        if p.blur_bins:  # neighbouring brightness bins share evidence
            trav = _blur_v(trav)
            obst = _blur_v(obst)
        return ((obst + p.prior) / (obst + trav + 2 * p.prior)).astype(np.float32)

    def classify(self, bins: np.ndarray) -> np.ndarray:
        return self.cost_table()[bins]


def _blur_v(hist: np.ndarray) -> np.ndarray:
    cube = hist.reshape(H_BINS, S_BINS, V_BINS)
    padded = np.pad(cube, ((0, 0), (0, 0), (1, 1)), mode="edge")
    return (0.25 * padded[..., :-2] + 0.5 * padded[..., 1:-1] + 0.25 * padded[..., 2:]).reshape(-1)
