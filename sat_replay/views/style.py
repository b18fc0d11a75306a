"""How things look: colours, line widths, draw order, the heat-map colour scale.

Sizes are in scene units (metres) unless named ``_ui``; a larger draw order is drawn on top.
"""

from __future__ import annotations

import zlib

import numpy as np

from sat_replay.log import fix

Rgb = tuple[int, int, int]

# Tableau 10: distinct, readable on the viewer's dark background
TARGET_PALETTE: tuple[Rgb, ...] = (
    (78, 121, 167),
    (242, 142, 43),
    (225, 87, 89),
    (118, 183, 178),
    (89, 161, 79),
    (237, 201, 72),
    (176, 122, 161),
    (255, 157, 167),
    (156, 117, 95),
    (186, 176, 172),
)
UAV_COLOURS: tuple[Rgb, ...] = fix.UAV_COLOURS
"""The colours the log's fixes carry (sat_replay.log.fix)."""
AREA_COLOUR: Rgb = (200, 200, 200)
CELL_COLOUR: Rgb = (90, 90, 90)
FOV_COLOUR: Rgb = (255, 255, 140)
WAYPOINT_COLOUR: Rgb = (170, 170, 170)
TENTATIVE_COLOUR: Rgb = (150, 150, 150)
"""Tentative tracks: grey, unlabelled, apart from the confirmed tracks' class colours."""
FALSE_ALARM_COLOUR: Rgb = (255, 40, 40)
STAGE_COLOURS: dict[str, Rgb] = {
    "mpctsp": (255, 120, 220),
    "traversal": (120, 200, 255),
    "trail": (255, 200, 80),
    "ocp": (120, 255, 120),
}

HEATMAP_OPACITY = 0.6
PLAN_ALPHA = 110
"""A planned path is the UAV's colour, translucent and wider than its (opaque) flown trail."""

DRAW_GRID = -10.0
DRAW_CELLS = -5.0
DRAW_AREA = -4.0
DRAW_TRAILS = 1.0
DRAW_PLAN = 2.0
DRAW_STAGES = 3.0
DRAW_TRACKS = 5.0
DRAW_TRUTH = 6.0
DRAW_DETECTIONS = 7.0
DRAW_UAV = 10.0

LINE_M = 3.0
THIN_LINE_M = 1.5
UAV_RADIUS_M = 18.0
TARGET_RADIUS_M = 12.0
TRACK_RADIUS_M = 9.0
DETECTION_RADIUS_M = 4.0
FALSE_ALARM_RADIUS_M = 6.0
TENTATIVE_RADIUS_M = 6.0
WAYPOINT_RADIUS_M = 10.0
ARROW_LENGTH_M = 120.0

TRAIL_WINDOW_S = 120.0
"""How far back the recent UAV and target paths reach."""
DETECTION_WINDOW_S = 5.0
"""How long a detection stays on screen."""


def target_colour(target_id: int) -> Rgb:
    return TARGET_PALETTE[target_id % len(TARGET_PALETTE)]


def uav_colour(uav_id: int) -> Rgb:
    return UAV_COLOURS[uav_id % len(UAV_COLOURS)]


def stage_colour(name: str) -> Rgb:
    known = STAGE_COLOURS.get(name)
    if known is not None:
        return known
    return TARGET_PALETTE[zlib.crc32(name.encode()) % len(TARGET_PALETTE)]


# viridis at 10 evenly spaced stops (matplotlib's colour map): perceptually uniform, readable
# for colour-blind viewers, dark for low and bright for high probability
_VIRIDIS = np.array(
    [
        (68, 1, 84),
        (72, 40, 120),
        (62, 73, 137),
        (49, 104, 142),
        (38, 130, 142),
        (31, 158, 137),
        (53, 183, 121),
        (110, 206, 88),
        (181, 222, 43),
        (253, 231, 37),
    ],
    dtype=float,
)


def viridis(values: np.ndarray, vmin: float, vmax: float) -> np.ndarray:
    """RGB uint8 colours (..., 3) of ``values`` on a linear scale from vmin to vmax (clipped);
    NaN maps to vmin."""
    span = vmax - vmin if vmax > vmin else 1.0
    u = np.clip((np.nan_to_num(np.asarray(values, dtype=float), nan=vmin) - vmin) / span, 0, 1)
    pos = u * (len(_VIRIDIS) - 1)
    lo = np.minimum(pos.astype(np.int64), len(_VIRIDIS) - 2)
    frac = (pos - lo)[..., None]
    rgb = _VIRIDIS[lo] * (1.0 - frac) + _VIRIDIS[lo + 1] * frac
    return np.round(rgb).astype(np.uint8)
