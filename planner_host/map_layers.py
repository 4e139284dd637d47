"""The mapper's layers: each holds its own grids and says how it changes the planner's cost of a cell.

In the spirit of Nav2's layered costmap: the mapper asks its layers in
order to work on the same cells (:class:`CellCost`), each adding what it
knows, and turns the result into one cost per cell (0 free … 253, 254
lethal, 255 unknown). A layer's grids (``grids()``) are what a saved map
holds for it, so a new layer is saved and restored with no further code.
To add one: subclass :class:`MapLayer`, give it its grids, an input method
that returns the cells it wrote, and ``combine``; then add it to
``Mapper.layers``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner_host.gridmap import GridSpec

UNKNOWN, LETHAL = 255, 254
T_UNKNOWN, T_GROUND, T_OBSTACLE, T_FAR = 0, 1, 2, 3
FAR_COST = 120  # a far, imprecise obstacle: dear to plan through, not forbidden

Cells = tuple[np.ndarray, np.ndarray]  # (ix, iy) grid indices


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
    # obstacle, dear to plan through, not forbidden (like a far one). Weighing keeps one
    # stray look (a depth-edge pixel, the pose's drift between looks) from growing a log by
    # a cell or dropping an obstacle cell into a corridor. The controllers keep the newest
    # look (``terrain``): weighed, a log end seen as ground from afar took five looks to
    # become an obstacle. The default is the paper's rule: with weighed cells robots came
    # round the cul-de-sac's corners closer and hit the corner trees (docs/results.md,
    # design decisions); ``--map-evidence 3`` turns weighing on.
    evidence_limit: int = 0
    evidence_confirm: int = 2


class CellCost:
    """The cost of some cells as the layers build it up: a soft cost, whether known, whether lethal."""

    def __init__(self, n: int) -> None:
        self.soft = np.zeros(n, np.int32)  # 0..253
        self.known = np.zeros(n, bool)
        self.lethal = np.zeros(n, bool)

    def cost(self) -> np.ndarray:
        return np.where(self.lethal, LETHAL, np.where(self.known, self.soft, UNKNOWN)).astype(np.uint8)


class MapLayer:
    """One layer of the map: its grids and its rule for the combined cost."""

    name = "layer"

    def __init__(self, grid: GridSpec, params: MapperParams) -> None:
        self.grid, self.params = grid, params

    def grids(self) -> dict[str, np.ndarray]:
        """The layer's grids by name: what a saved map holds for it."""
        return {}

    def restored(self, saved: set[str]) -> None:
        """Called after a load that found the grids named in ``saved``."""

    def combine(self, ix: np.ndarray, iy: np.ndarray, cells: CellCost) -> None:
        """Add what this layer knows of cells (ix, iy) to ``cells``, in the mapper's layer order."""
        raise NotImplementedError


class ColourLayer(MapLayer):
    """Colour traversability, newest look wins: makes a cell dearer, never lethal to the planner."""

    name = "colour"

    def __init__(self, grid: GridSpec, params: MapperParams) -> None:
        super().__init__(grid, params)
        n = grid.cells
        self.colour = np.full((n, n), 255, np.uint8)  # 0..254 = cost 0..1, 255 unknown
        self.colour_seen = np.full((n, n), -np.inf, np.float32)  # when (s) each cell was last seen

    def grids(self) -> dict[str, np.ndarray]:
        return {"colour": self.colour, "colour_seen": self.colour_seen}

    def add(self, ix, iy, keep, cost, confidence, stamp: float | None) -> Cells:
        keep &= (np.asarray(confidence) >= self.params.colour_min_confidence) & np.isfinite(cost)
        ix, iy = ix[keep], iy[keep]
        self.colour[iy, ix] = np.clip(np.asarray(cost)[keep] * 254, 0, 254).astype(np.uint8)
        if stamp is not None:
            self.colour_seen[iy, ix] = stamp
        return ix, iy

    def combine(self, ix, iy, cells: CellCost) -> None:
        colour = self.colour[iy, ix]
        cells.known |= colour != 255
        cells.soft = np.maximum(cells.soft, np.where(colour == 255, 0, colour).astype(np.int32) * 200 // 254)


class StereoLayer(MapLayer):
    """Stereo terrain: the newest look per cell (the controllers'), and the planner's cells.

    The planner's cells (``settled``) are the terrain itself unless
    ``MapperParams.evidence_limit`` has them weigh obstacle looks against ground looks.
    """

    name = "stereo"

    def __init__(self, grid: GridSpec, params: MapperParams) -> None:
        super().__init__(grid, params)
        n = grid.cells
        self.terrain = np.zeros((n, n), np.uint8)  # T_* kinds, the newest look: the controllers' stereo cells
        self.height = np.zeros((n, n), np.float32)
        self.evidence = np.zeros((n, n), np.int8)  # obstacle looks minus ground looks, saturated
        self.weighing = params.evidence_limit > 0
        # T_* kinds the planner plans on: weighed by the evidence, or (newest-wins) the terrain itself
        self.settled = np.zeros((n, n), np.uint8) if self.weighing else self.terrain
        self.terrain_seen = np.full((n, n), -np.inf, np.float32)  # when (s) each cell was last seen

    def grids(self) -> dict[str, np.ndarray]:
        grids = {"terrain": self.terrain, "height": self.height, "terrain_seen": self.terrain_seen}
        if self.weighing:  # newest-wins: the planner's cells are the terrain's
            grids.update(evidence=self.evidence, settled=self.settled)
        return grids

    def restored(self, saved: set[str]) -> None:
        if self.weighing and "settled" not in saved:  # a map saved newest-wins: one confirmed look each
            self.settled[...] = self.terrain
            self.evidence[...] = np.select([self.terrain == T_OBSTACLE, self.terrain == T_GROUND],
                                           [self.params.evidence_confirm, -1], 0)

    def add(self, ix, iy, keep, kind, height, confidence, stamp: float | None) -> Cells:
        keep &= np.asarray(confidence) >= self.params.terrain_min_confidence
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
        return ix, iy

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

    def combine(self, ix, iy, cells: CellCost) -> None:
        terrain = self.settled[iy, ix]
        cells.known |= terrain != T_UNKNOWN
        cells.lethal |= terrain == T_OBSTACLE
        cells.soft = np.where(terrain == T_GROUND, cells.soft // 2, cells.soft)  # flat ground: trust colour less
        cells.soft = np.where(terrain == T_FAR, np.maximum(cells.soft, FAR_COST), cells.soft)


class MarkLayer(MapLayer):
    """Lethal marks the robot itself put down, kept until cleared: disks in one boolean grid."""

    def __init__(self, grid: GridSpec, params: MapperParams) -> None:
        super().__init__(grid, params)
        self.marks = np.zeros((grid.cells, grid.cells), bool)

    def grids(self) -> dict[str, np.ndarray]:
        return {self.name: self.marks}

    def mark(self, x: float, y: float, radius: float) -> Cells:
        ix, iy = self.grid.disk(x, y, radius)
        self.marks[iy, ix] = True
        return ix, iy

    def clear_near(self, x: float, y: float, radius: float) -> Cells:
        ix, iy = self.grid.disk(x, y, radius)
        keep = self.marks[iy, ix]
        ix, iy = ix[keep], iy[keep]
        self.marks[iy, ix] = False
        return ix, iy

    def clear(self) -> Cells:
        iy, ix = np.nonzero(self.marks)
        self.marks[:] = False
        return ix, iy

    def combine(self, ix, iy, cells: CellCost) -> None:
        cells.lethal |= self.marks[iy, ix]


class HazardLayer(MarkLayer):
    """Bumper hits, motor-current spikes and wheel slip where the robot met them."""

    name = "hazard"


class FeedbackLayer(MarkLayer):
    """The points the controllers put in where the plan asked for what the body cannot drive (paper §IV)."""

    name = "feedback"
