"""The mapper: global 0.1 m grids built only from what the robot senses.

Layers (paper §III-B, ``planner_host/map_layers.py``): stereo terrain and
colour traversability, where the newest information overwrites the old; the
planner's stereo cells, which are the terrain layer itself unless
``MapperParams.evidence_limit`` has them weigh obstacle looks against ground
looks (the controllers always keep the newest look); a hazard layer of bumper
hits, motor-current spikes and wheel slip, kept; and the feedback layer of
points the controllers put in (§IV), kept. They combine into one planning
cost per cell (0 free … 253, 254 lethal, 255 unknown), and the cells whose
cost changed are handed on to the planner — "the mapper passes on points
which have been modified". A layer's grids are readable on the mapper by
name (``mapper.terrain``, ``mapper.hazard``, …).
"""

from __future__ import annotations

import threading
import zipfile
from pathlib import Path

import numpy as np

from planner_host.gridmap import GridSpec
from planner_host.map_layers import (  # noqa: F401  (the map's constants, read from here by its users)
    FAR_COST,
    LETHAL,
    T_FAR,
    T_GROUND,
    T_OBSTACLE,
    T_UNKNOWN,
    UNKNOWN,
    CellCost,
    Cells,
    ColourLayer,
    FeedbackLayer,
    HazardLayer,
    MapLayer,
    MapperParams,
    StereoLayer,
)


class Mapper:
    def __init__(self, grid: GridSpec, params: MapperParams | None = None) -> None:
        self.grid = grid
        self.params = params or MapperParams()
        self.colour_layer = ColourLayer(grid, self.params)
        self.stereo = StereoLayer(grid, self.params)
        self.hazards = HazardLayer(grid, self.params)
        self.feedback_layer = FeedbackLayer(grid, self.params)
        # The order the cost is built in: colour's soft cost first, which stereo then tempers.
        self.layers: list[MapLayer] = [self.colour_layer, self.stereo, self.hazards, self.feedback_layer]
        n = grid.cells
        self.cost = np.full((n, n), UNKNOWN, np.uint8)
        self.lock = threading.RLock()

    def __getattr__(self, name: str) -> np.ndarray:
        """A layer's grid by its name (``mapper.terrain``, ``mapper.feedback``)."""
        for layer in self.__dict__.get("layers", ()):
            grids = layer.grids()
            if name in grids:
                return grids[name]
        if name in ("evidence", "settled") and "stereo" in self.__dict__:  # newest-wins: the terrain itself
            return self.stereo.settled if name == "settled" else self.stereo.evidence
        raise AttributeError(f"{type(self).__name__} has no attribute or map grid {name!r}")

    # --- inputs --------------------------------------------------------------

    def _cells(self, x, y):
        ix, iy = self.grid.index(np.asarray(x, np.float64), np.asarray(y, np.float64))
        keep = self.grid.inside(ix, iy) & np.isfinite(x) & np.isfinite(y)
        return ix, iy, keep

    def add_terrain(self, x, y, kind, height, confidence, stamp: float | None = None) -> Cells:
        """Stereo looks (kind 0 ground, 1 obstacle, 2 far obstacle) taken at ``stamp``; the changed cells."""
        ix, iy, keep = self._cells(x, y)
        with self.lock:
            return self._recompute(*self.stereo.add(ix, iy, keep, kind, height, confidence, stamp))

    def add_colour(self, x, y, cost, confidence, stamp: float | None = None) -> Cells:
        ix, iy, keep = self._cells(x, y)
        with self.lock:
            return self._recompute(*self.colour_layer.add(ix, iy, keep, cost, confidence, stamp))

    def add_hazard(self, x: float, y: float) -> Cells:
        with self.lock:
            return self._recompute(*self.hazards.mark(x, y, self.params.hazard_radius))

    def add_feedback(self, x: float, y: float, radius: float) -> Cells:
        with self.lock:
            return self._recompute(*self.feedback_layer.mark(x, y, radius))

    def clear_hazards_near(self, x: float, y: float, radius: float) -> Cells:
        """Forget the hazard cells within ``radius`` of (x, y) (the cells whose cost changed)."""
        with self.lock:
            return self._recompute(*self.hazards.clear_near(x, y, radius))

    def clear_feedback(self) -> Cells:
        """Forget every feedback point (the cells whose cost changed)."""
        with self.lock:
            return self._recompute(*self.feedback_layer.clear())

    # --- the combined cost ----------------------------------------------------------

    def _recompute(self, ix: np.ndarray, iy: np.ndarray) -> Cells:
        """Recompute the combined cost of cells from every layer; return those that changed."""
        if len(ix) == 0:
            return ix, iy
        cells = CellCost(len(ix))
        for layer in self.layers:
            layer.combine(ix, iy, cells)
        new = cells.cost()
        old = self.cost[iy, ix]
        changed = new != old
        self.cost[iy[changed], ix[changed]] = new[changed]
        return ix[changed], iy[changed]

    # --- outputs ---------------------------------------------------------------------

    def known_box(self, margin: int = 20) -> tuple[int, int, int, int] | None:
        with self.lock:
            rows = np.nonzero((self.cost != UNKNOWN).any(axis=1))[0]
            if len(rows) == 0:
                return None
            cols = np.nonzero((self.cost != UNKNOWN).any(axis=0))[0]
        n = self.grid.cells
        return (max(0, cols[0] - margin), max(0, rows[0] - margin), min(n, cols[-1] + margin + 1),
                min(n, rows[-1] + margin + 1))

    def occupancy(self) -> tuple[np.ndarray, tuple[int, int]] | None:
        """The combined map as occupancy (-1 unknown, 0..100), cropped to what is known."""
        box = self.known_box()
        if box is None:
            return None
        x0, y0, x1, y1 = box
        with self.lock:
            cost = self.cost[y0:y1, x0:x1].astype(np.int32)
        occ = np.where(cost == UNKNOWN, -1, np.where(cost == LETHAL, 100, cost * 99 // 253)).astype(np.int8)
        return occ, (x0, y0)

    def grids(self) -> dict[str, np.ndarray]:
        """Every grid a saved map holds: each layer's and the combined cost."""
        grids = {name: array for layer in self.layers for name, array in layer.grids().items()}
        grids["cost"] = self.cost
        return grids

    def save(self, path: Path) -> None:
        with self.lock:
            layers = {name: array.copy() for name, array in self.grids().items()}
        layers["grid"] = np.array([self.grid.resolution, self.grid.size_m, self.grid.origin_x, self.grid.origin_y])
        tmp = path.with_suffix(".tmp.npz")
        # zlib level 1 rather than np.savez_compressed's 6: the save runs in the planner's cycle
        # every few seconds, and level 1 takes well under half the time for a map a quarter larger.
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as archive:
            for name, layer in layers.items():
                with archive.open(f"{name}.npy", "w", force_zip64=True) as member:
                    np.lib.format.write_array(member, layer, allow_pickle=False)
        tmp.replace(path)  # atomic: a crash mid-save leaves the previous map

    def load(self, path: Path) -> bool:
        """Restore grids saved by ``save`` for the same grid; False if there is nothing usable."""
        try:
            data = np.load(path)
            spec = tuple(float(v) for v in data["grid"])
        except (OSError, ValueError, KeyError):
            return False
        if spec != (self.grid.resolution, self.grid.size_m, self.grid.origin_x, self.grid.origin_y):
            return False
        with self.lock:
            saved = set(data.files)
            for name, array in self.grids().items():
                if name in saved:
                    array[...] = data[name]
            for layer in self.layers:
                layer.restored(saved)
        return True
