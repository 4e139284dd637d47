"""The global grid: 0.1 m cells over a square area of the ``map`` frame."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class GridSpec:
    resolution: float = 0.1
    size_m: float = 200.0  # the grid spans [-size/2, size/2) in x and y around origin
    origin_x: float = -100.0
    origin_y: float = -100.0

    @classmethod
    def centred(cls, size_m: float = 200.0, resolution: float = 0.1, cx: float = 0.0, cy: float = 0.0) -> GridSpec:
        return cls(resolution, size_m, cx - size_m / 2, cy - size_m / 2)

    @property
    def cells(self) -> int:
        return int(round(self.size_m / self.resolution))

    def index(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        ix = np.floor((np.asarray(x) - self.origin_x) / self.resolution).astype(np.int64)
        iy = np.floor((np.asarray(y) - self.origin_y) / self.resolution).astype(np.int64)
        return ix, iy

    def inside(self, ix, iy) -> np.ndarray:
        n = self.cells
        return (ix >= 0) & (iy >= 0) & (ix < n) & (iy < n)

    def centre(self, ix, iy) -> tuple[np.ndarray, np.ndarray]:
        return (self.origin_x + (np.asarray(ix) + 0.5) * self.resolution,
                self.origin_y + (np.asarray(iy) + 0.5) * self.resolution)

    def disk(self, x: float, y: float, radius: float) -> tuple[np.ndarray, np.ndarray]:
        """Cells whose centres lie within ``radius`` of (x, y) (at least the cell holding the point)."""
        r = int(np.ceil(radius / self.resolution))
        cx, cy = self.index(x, y)
        dx, dy = np.meshgrid(np.arange(-r, r + 1), np.arange(-r, r + 1))
        ix, iy = (cx + dx).reshape(-1), (cy + dy).reshape(-1)
        px, py = self.centre(ix, iy)
        keep = ((px - x) ** 2 + (py - y) ** 2 <= radius ** 2) | ((ix == cx) & (iy == cy))
        keep &= self.inside(ix, iy)
        return ix[keep], iy[keep]
