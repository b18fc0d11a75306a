"""A small reader for TSPLIB95 symmetric instances with ``EDGE_WEIGHT_TYPE`` EUC_2D.

Reads ``.tsp`` files (``NODE_COORD_SECTION``) and ``.opt.tour`` files (``TOUR_SECTION``), and builds
the TSPLIB distance matrix d(i, j) = nint(sqrt(dx² + dy²)) with nint(x) = int(x + 0.5).
Headers may be written ``KEY: VALUE`` or ``KEY : VALUE``.

Reference: G. Reinelt, "TSPLIB 95", Universität Heidelberg (1995), section 2.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sat_replay.errors import SatReplayError


class TsplibFormatError(SatReplayError, ValueError):
    """A TSPLIB file that this reader cannot read; the message names the file and line."""

    def __init__(self, path: Path, line_no: int, reason: str) -> None:
        self.path = path
        self.line_no = line_no
        self.reason = reason
        where = f"{path}:{line_no}" if line_no > 0 else str(path)
        super().__init__(f"{where}: {reason}")


@dataclass(frozen=True)
class TsplibInstance:
    """A symmetric EUC_2D instance. ``points`` is (n, 2) in the file's units, row i is node i + 1
    of the file (TSPLIB numbers nodes from 1, this class from 0)."""

    name: str
    comment: str
    edge_weight_type: str
    points: np.ndarray

    @property
    def dimension(self) -> int:
        return int(self.points.shape[0])

    def distance_matrix(self) -> np.ndarray:
        """The (n, n) int64 TSPLIB EUC_2D distance matrix."""
        return euc2d_matrix(self.points)


def euc2d_matrix(points: np.ndarray) -> np.ndarray:
    """TSPLIB EUC_2D distances: d(i, j) = nint(sqrt(dx² + dy²)), nint(x) = int(x + 0.5).

    ``points`` is (n, 2); returns an (n, n) symmetric int64 matrix with a zero diagonal.
    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"points must have shape (n, 2), got {pts.shape}")
    diff = pts[:, None, :] - pts[None, :, :]
    exact = np.sqrt(np.einsum("ijk,ijk->ij", diff, diff))
    # int(x + 0.5) truncates toward zero; x >= 0 here, so floor is the same thing.
    return np.floor(exact + 0.5).astype(np.int64)


def tour_length(distances: np.ndarray, tour: np.ndarray | list[int]) -> float:
    """Length of the closed tour (0-based node order) under ``distances``."""
    order = np.asarray(tour, dtype=np.int64)
    return float(np.asarray(distances)[order, np.roll(order, -1)].sum())


def _split_header(line: str) -> tuple[str, str] | None:
    if ":" not in line:
        return None
    key, value = line.split(":", 1)
    return key.strip().upper(), value.strip()


def _read_lines(path: Path) -> list[str]:
    try:
        return path.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError as exc:
        raise TsplibFormatError(path, 0, f"cannot read the file ({exc.strerror})") from exc


def read_tsp(path: str | Path) -> TsplibInstance:
    """Read a TSPLIB ``.tsp`` file of ``TYPE: TSP`` and ``EDGE_WEIGHT_TYPE: EUC_2D``."""
    file = Path(path)
    lines = _read_lines(file)
    header: dict[str, str] = {}
    coords: dict[int, tuple[float, float]] = {}
    in_coords = False
    for line_no, raw in enumerate(lines, start=1):
        line = raw.strip()
        if not line:
            continue
        if line == "EOF":
            break
        if in_coords:
            fields = line.split()
            if len(fields) != 3:
                raise TsplibFormatError(file, line_no, f"expected 'index x y', got {line!r}")
            try:
                index, x, y = int(fields[0]), float(fields[1]), float(fields[2])
            except ValueError as exc:
                raise TsplibFormatError(file, line_no, f"bad coordinate line {line!r}") from exc
            if index in coords:
                raise TsplibFormatError(file, line_no, f"node {index} given twice")
            coords[index] = (x, y)
            continue
        if line.upper().startswith("NODE_COORD_SECTION"):
            in_coords = True
            continue
        split = _split_header(line)
        if split is None:
            raise TsplibFormatError(
                file, line_no, f"expected 'KEY: VALUE' or a section, got {line!r}"
            )
        header[split[0]] = split[1]

    weight_type = header.get("EDGE_WEIGHT_TYPE", "").upper()
    if weight_type != "EUC_2D":
        raise TsplibFormatError(
            file, 0, f"EDGE_WEIGHT_TYPE is {weight_type or 'missing'!r}; only EUC_2D is supported"
        )
    problem_type = header.get("TYPE", "TSP").upper()
    if problem_type != "TSP":
        raise TsplibFormatError(
            file, 0, f"TYPE is {problem_type!r}; only symmetric TSP is supported"
        )
    return TsplibInstance(
        name=header.get("NAME", file.stem),
        comment=header.get("COMMENT", ""),
        edge_weight_type=weight_type,
        points=_coords_array(file, coords, header.get("DIMENSION")),
    )


def _coords_array(
    file: Path, coords: dict[int, tuple[float, float]], dimension: str | None
) -> np.ndarray:
    if not coords:
        raise TsplibFormatError(file, 0, "no NODE_COORD_SECTION entries")
    n = len(coords)
    if dimension is not None and int(dimension) != n:
        raise TsplibFormatError(file, 0, f"DIMENSION is {dimension} but {n} nodes are listed")
    if sorted(coords) != list(range(1, n + 1)):
        raise TsplibFormatError(file, 0, f"node indices are not 1..{n}")
    return np.array([coords[i] for i in range(1, n + 1)], dtype=float)


def read_tour(path: str | Path) -> np.ndarray:
    """Read a TSPLIB ``.tour`` / ``.opt.tour`` file; returns the 0-based node order (int64)."""
    file = Path(path)
    lines = _read_lines(file)
    header: dict[str, str] = {}
    nodes: list[int] = []
    in_tour = False
    for line_no, raw in enumerate(lines, start=1):
        line = raw.strip()
        if not line or line == "EOF":
            if line == "EOF":
                break
            continue
        if in_tour:
            for field in line.split():
                try:
                    value = int(field)
                except ValueError as exc:
                    raise TsplibFormatError(file, line_no, f"bad tour entry {field!r}") from exc
                if value == -1:
                    in_tour = False
                    break
                nodes.append(value - 1)
            continue
        if line.upper().startswith("TOUR_SECTION"):
            in_tour = True
            continue
        split = _split_header(line)
        if split is None:
            raise TsplibFormatError(
                file, line_no, f"expected 'KEY: VALUE' or a section, got {line!r}"
            )
        header[split[0]] = split[1]
    tour = np.array(nodes, dtype=np.int64)
    n = tour.size
    if n == 0:
        raise TsplibFormatError(file, 0, "no TOUR_SECTION entries")
    dimension = header.get("DIMENSION")
    if dimension is not None and int(dimension) != n:
        raise TsplibFormatError(file, 0, f"DIMENSION is {dimension} but the tour has {n} nodes")
    if not np.array_equal(np.sort(tour), np.arange(n)):
        raise TsplibFormatError(file, 0, f"the tour is not a permutation of nodes 1..{n}")
    return tour
