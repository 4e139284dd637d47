"""The mapper: global 0.1 m grids built only from what the robot senses.

Layers (paper §III-B): stereo terrain and colour traversability, where the
newest information overwrites the old; the planner's stereo cells, which are
the terrain layer itself unless ``MapperParams.evidence_limit`` has them weigh
obstacle looks against ground looks (the controllers always keep the newest
look); a hazard layer of bumper hits, motor-current spikes and wheel slip, kept; and the feedback layer of points
the controllers put in (§IV), kept. They combine into one planning cost per
cell (0 free … 253, 254 lethal, 255 unknown), and the cells whose cost
changed are handed on to the planner — "the mapper passes on points which
have been modified".
"""

from __future__ import annotations

import threading
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planner_host.gridmap import GridSpec

UNKNOWN, LETHAL = 255, 254
T_UNKNOWN, T_GROUND, T_OBSTACLE, T_FAR = 0, 1, 2, 3
LAYERS = ("terrain", "height", "evidence", "settled", "colour", "hazard", "feedback", "cost", "terrain_seen",
          "colour_seen")
FAR_COST = 120  # a far, imprecise obstacle: dear to plan through, not forbidden


@dataclass
class MapperParams:
    # Colour cost from which a cell is a colour obstacle to the controllers (veto-colour,
    # avoid-colour). To the planner colour only makes a cell dearer: a log's pixels seen
    # from afar land half a metre off, and as lethal cells they closed passages that were open.
    colour_lethal: float = 0.8
    colour_min_confidence: float = 0.3
    hazard_radius: float = 0.2
    terrain_min_confidence: float = 0.2
    # The planner's stereo cells (``settled``) weigh their looks: the difference of obstacle
    # and ground looks, saturating at ``evidence_limit`` (0: the paper's newest look wins).
    # A cell is an obstacle from ``evidence_confirm`` more obstacle than ground looks and
    # stays one until its ground looks outnumber them; with fewer it is an unconfirmed
    # obstacle, dear to plan through, not forbidden (like a far one). Newest-wins let one
    # stray look -- a depth-edge pixel, the pose's drift between looks -- grow a log by a
    # cell or drop an obstacle cell into a 1.2 m corridor, and the cul-de-sac's 0.80 m
    # opening and the corridor behind it closed to the optimistic planner (docs/results.md).
    # The controllers keep the newest look (``terrain``): weighed, a log end seen as ground
    # from afar took five looks to become an obstacle, and the robot hit it. The default is
    # the paper's rule: with weighed cells (3) robots came round the U's corners closer and
    # hit the corner trees three times in about twenty vetoing runs, none in Session 3's
    # fifteen with newest-wins (docs/results.md); ``--map-evidence 3`` turns weighing on.
    evidence_limit: int = 0
    evidence_confirm: int = 2


class Mapper:
    def __init__(self, grid: GridSpec, params: MapperParams | None = None) -> None:
        self.grid = grid
        self.params = params or MapperParams()
        n = grid.cells
        self.terrain = np.zeros((n, n), np.uint8)  # T_* kinds, the newest look: the controllers' stereo cells
        self.height = np.zeros((n, n), np.float32)
        self.evidence = np.zeros((n, n), np.int8)  # obstacle looks minus ground looks, saturated
        # T_* kinds the planner plans on: weighed by the evidence, or (newest-wins) the terrain itself
        self.weighing = self.params.evidence_limit > 0
        self.settled = np.zeros((n, n), np.uint8) if self.weighing else self.terrain
        self.colour = np.full((n, n), 255, np.uint8)  # 0..254 = cost 0..1, 255 unknown
        # when (s) each cell's newest terrain / colour look was taken; -inf: not known (long ago)
        self.terrain_seen = np.full((n, n), -np.inf, np.float32)
        self.colour_seen = np.full((n, n), -np.inf, np.float32)
        self.hazard = np.zeros((n, n), bool)
        self.feedback = np.zeros((n, n), bool)
        self.cost = np.full((n, n), UNKNOWN, np.uint8)
        self.lock = threading.RLock()
        self.integrated = 0

    # --- inputs --------------------------------------------------------------

    def _cells(self, x, y):
        ix, iy = self.grid.index(np.asarray(x, np.float64), np.asarray(y, np.float64))
        keep = self.grid.inside(ix, iy) & np.isfinite(x) & np.isfinite(y)
        return ix, iy, keep

    def add_terrain(self, x, y, kind, height, confidence, stamp: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Stereo looks (kind 0 ground, 1 obstacle, 2 far obstacle) taken at ``stamp``; the changed cells."""
        ix, iy, keep = self._cells(x, y)
        keep &= np.asarray(confidence) >= self.params.terrain_min_confidence
        with self.lock:
            ix, iy = ix[keep], iy[keep]
            kind = np.asarray(kind)[keep]
            height = np.asarray(height, np.float32)[keep]
            new = np.array([T_GROUND, T_OBSTACLE, T_FAR], np.uint8)[np.clip(kind, 0, 2).astype(np.int64)]
            near = new != T_FAR
            self._weigh(ix[near], iy[near], new[near])
            # A far look does not overrule what a near look found (an obstacle placed to a cell).
            far = ~near & (self.terrain[iy, ix] != T_OBSTACLE)
            self.terrain[iy[near], ix[near]] = new[near]
            self.terrain[iy[far], ix[far]] = T_FAR
            if self.weighing:
                far_settled = ~near & (self.settled[iy, ix] != T_OBSTACLE)
                self.settled[iy[far_settled], ix[far_settled]] = T_FAR
            self.height[iy[near | far], ix[near | far]] = height[near | far]
            if stamp is not None:
                self.terrain_seen[iy[near | far], ix[near | far]] = stamp
            return self._recompute(ix, iy)

    def _weigh(self, ix: np.ndarray, iy: np.ndarray, looks: np.ndarray) -> None:
        """Count near looks (ground or obstacle) into the evidence and settle those cells' kind."""
        if not self.weighing:  # newest wins: the planner's cells are the terrain, written by the caller
            return
        limit = self.params.evidence_limit
        flat = iy.astype(np.int64) * self.grid.cells + ix
        cells, which = np.unique(flat, return_inverse=True)
        votes = np.zeros(len(cells), np.int16)
        np.add.at(votes, which.ravel(), np.where(looks == T_OBSTACLE, 1, -1).astype(np.int16))
        evidence = self.evidence.ravel()
        total = np.clip(evidence[cells].astype(np.int16) + votes, -limit, limit)
        evidence[cells] = total
        newest = np.zeros(len(cells), np.uint8)
        newest[which.ravel()] = looks  # the last write of a repeated cell wins
        before = self.settled.ravel()[cells]
        # A tie changes nothing: a cell flips only when the other kind outnumbers it (a cell
        # with no near kind yet takes the newest look). A cell short of confirmation is an
        # unconfirmed obstacle, which the planner only finds dear -- like a far one.
        near_kind = (before == T_GROUND) | (before == T_OBSTACLE)
        tie = np.where(near_kind, before, np.where(newest == T_OBSTACLE, T_FAR, T_GROUND))
        kind = np.select([total >= self.params.evidence_confirm, (total > 0) & (before == T_OBSTACLE), total > 0,
                          total < 0], [T_OBSTACLE, T_OBSTACLE, T_FAR, T_GROUND], tie).astype(np.uint8)
        self.settled.ravel()[cells] = kind

    def add_colour(self, x, y, cost, confidence, stamp: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        ix, iy, keep = self._cells(x, y)
        keep &= (np.asarray(confidence) >= self.params.colour_min_confidence) & np.isfinite(cost)
        with self.lock:
            ix, iy = ix[keep], iy[keep]
            self.colour[iy, ix] = np.clip(np.asarray(cost)[keep] * 254, 0, 254).astype(np.uint8)
            if stamp is not None:
                self.colour_seen[iy, ix] = stamp
            return self._recompute(ix, iy)

    def add_hazard(self, x: float, y: float) -> tuple[np.ndarray, np.ndarray]:
        with self.lock:
            ix, iy = self.grid.disk(x, y, self.params.hazard_radius)
            self.hazard[iy, ix] = True
            return self._recompute(ix, iy)

    def add_feedback(self, x: float, y: float, radius: float) -> tuple[np.ndarray, np.ndarray]:
        with self.lock:
            ix, iy = self.grid.disk(x, y, radius)
            self.feedback[iy, ix] = True
            return self._recompute(ix, iy)

    def clear_hazards_near(self, x: float, y: float, radius: float) -> tuple[np.ndarray, np.ndarray]:
        """Forget the hazard cells within ``radius`` of (x, y) (the cells whose cost changed)."""
        with self.lock:
            ix, iy = self.grid.disk(x, y, radius)
            keep = self.hazard[iy, ix]
            ix, iy = ix[keep], iy[keep]
            self.hazard[iy, ix] = False
            return self._recompute(ix, iy)

    def clear_feedback(self) -> tuple[np.ndarray, np.ndarray]:
        """Forget every feedback point (the cells whose cost changed)."""
        with self.lock:
            iy, ix = np.nonzero(self.feedback)
            self.feedback[:] = False
            return self._recompute(ix, iy)

    # --- the combined cost ----------------------------------------------------------

    def _recompute(self, ix: np.ndarray, iy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Recompute the combined cost of cells; return those that changed."""
        self.integrated += 1
        if len(ix) == 0:
            return ix, iy
        terrain = self.settled[iy, ix]
        colour = self.colour[iy, ix]
        lethal = (terrain == T_OBSTACLE) | self.hazard[iy, ix] | self.feedback[iy, ix]
        known = (terrain != T_UNKNOWN) | (colour != 255)
        soft = np.where(colour == 255, 0, colour).astype(np.int32) * 200 // 254
        soft = np.where(terrain == T_GROUND, soft // 2, soft)  # stereo saw flat ground: trust colour less
        soft = np.where(terrain == T_FAR, np.maximum(soft, FAR_COST), soft)
        new = np.where(lethal, LETHAL, np.where(known, soft, UNKNOWN)).astype(np.uint8)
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

    def save(self, path: Path) -> None:
        with self.lock:
            layers = {name: getattr(self, name).copy() for name in self._layers()}
        layers["grid"] = np.array([self.grid.resolution, self.grid.size_m, self.grid.origin_x, self.grid.origin_y])
        tmp = path.with_suffix(".tmp.npz")
        # np.savez_compressed's zlib level 6 took 34 ms of CPU for a 54 m map every 5 s, in the
        # planner's cycle; level 1 takes 14 ms for 0.20 MB instead of 0.16 (uncompressed: 5 MB).
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as archive:
            for name, layer in layers.items():
                with archive.open(f"{name}.npy", "w", force_zip64=True) as member:
                    np.lib.format.write_array(member, layer, allow_pickle=False)
        tmp.replace(path)  # atomic: a crash mid-save leaves the previous map

    def _layers(self) -> tuple[str, ...]:
        """The layers a saved map holds: without weighing the planner's cells are the terrain's."""
        return LAYERS if self.weighing else tuple(n for n in LAYERS if n not in ("evidence", "settled"))

    def load(self, path: Path) -> bool:
        """Restore layers saved by ``save`` for the same grid; False if there is nothing usable."""
        try:
            data = np.load(path)
            spec = tuple(float(v) for v in data["grid"])
        except (OSError, ValueError, KeyError):
            return False
        if spec != (self.grid.resolution, self.grid.size_m, self.grid.origin_x, self.grid.origin_y):
            return False
        with self.lock:
            for name in self._layers():
                if name in data:
                    getattr(self, name)[...] = data[name]
            if self.weighing and "settled" not in data:  # a map saved newest-wins: one confirmed look each
                self.settled[...] = self.terrain
                self.evidence[...] = np.select([self.terrain == T_OBSTACLE, self.terrain == T_GROUND],
                                               [self.params.evidence_confirm, -1], 0)
        return True
