"""The oedometer's geometry, each formula once: the six walls' areas and box volume, the
equal layers (layer 1 on top), the grains' volumes and void ratio, the overlapping pairs of a
packing and each grain's contacts. Walls are (xlo, xhi, ylo, yhi, zlo, zhi) in metres.

Pure numpy/scipy: no LAMMPS."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

WALLS = ("xlo", "xhi", "ylo", "yhi", "zlo", "zhi")


def face_axis(face: str) -> int:
    """The axis (0 x, 1 y, 2 z) the wall named `face` (one of WALLS) is normal to."""
    return WALLS.index(face) // 2


def base_area(walls_m) -> float:
    """The area between the lateral walls (m2): the z walls' area, the oedometer's section."""
    return (walls_m[1] - walls_m[0]) * (walls_m[3] - walls_m[2])


def face_area(walls_m, face: int) -> float:
    """The area of wall `face` (index into WALLS) between the other two axes' walls (m2)."""
    a = face // 2
    b, c = (a + 1) % 3, (a + 2) % 3
    return (walls_m[2 * b + 1] - walls_m[2 * b]) * (walls_m[2 * c + 1] - walls_m[2 * c])


def height(walls_m) -> float:
    """The distance between the z walls (m)."""
    return walls_m[5] - walls_m[4]


def box_volume(walls_m) -> float:
    """V_T = dx dy dz between the walls (Eq 45)."""
    w = np.asarray(walls_m, dtype=float)
    return float((w[1] - w[0]) * (w[3] - w[2]) * (w[5] - w[4]))


def grain_volumes(radii_m) -> np.ndarray:
    """Each sphere's volume (m3)."""
    return 4.0 / 3.0 * np.pi * np.asarray(radii_m, dtype=float) ** 3


def grain_mass(radius_m, density_kg_m3: float):
    """A sphere's mass (kg), rho (4/3) pi r^3."""
    return density_kg_m3 * 4.0 / 3.0 * np.pi * radius_m**3


def grain_volume(radii_m) -> float:
    """The spheres' volume (m3): incompressible grains."""
    return float(np.sum(grain_volumes(radii_m)))


def void_ratio(box_volume_m3: float, grain_volume_m3: float) -> float:
    """e = V_voids / V_grains with incompressible grains (docs/method.md s.3)."""
    return box_volume_m3 / grain_volume_m3 - 1.0


# --- equal layers, layer 1 on top (the drained face of the paper's oedometer) -------------------

def layer_depth_fractions(layers: int) -> np.ndarray:
    """Depth fractions 0, 1/N, ..., 1 from the top of N equal-thickness layers."""
    if layers < 1:
        raise ValueError(f"need at least one layer, got {layers}")
    return np.arange(layers + 1) / layers


def layer_bounds(walls_m, layers: int) -> list[tuple[float, float]]:
    """(z_bottom, z_top) of each of N equal layers between the z walls, layer 1 on top."""
    lo, hi = walls_m[4], walls_m[5]
    h = (hi - lo) / layers
    return [(hi - (l + 1) * h, hi - l * h) for l in range(layers)]


def layer_thicknesses(walls_m, layers: int) -> np.ndarray:
    """The N equal layers' thicknesses (m), layer 1 on top (layer_bounds' differences)."""
    return np.array([top - bottom for bottom, top in layer_bounds(walls_m, layers)])


def layer_of_depth(depth_fraction, layers: int) -> np.ndarray:
    """The layer (1 on top) holding each depth fraction from the top; outside [0, 1] the end
    layers."""
    return np.clip((np.asarray(depth_fraction, dtype=float) * layers).astype(int) + 1, 1, layers)


# --- the packing's contacts -----------------------------------------------------------------

@dataclass(frozen=True)
class Pairs:
    """Sphere pairs closer than the sum of their radii: i < j (indices into the arrays given),
    their centre distance and overlap (m, > 0)."""
    i: np.ndarray
    j: np.ndarray
    distance_m: np.ndarray
    overlap_m: np.ndarray

    def __len__(self) -> int:
        return len(self.i)


def overlapping_pairs(positions_m, radii_m) -> Pairs:
    """Every pair of overlapping spheres (cKDTree within the largest diameter)."""
    x, r = np.asarray(positions_m, dtype=float), np.asarray(radii_m, dtype=float)
    pairs = cKDTree(x).query_pairs(2.0 * r.max(), output_type="ndarray").reshape(-1, 2) if len(x) else np.zeros((0, 2), int)
    i, j = pairs[:, 0], pairs[:, 1]
    d = np.linalg.norm(x[i] - x[j], axis=1)
    overlap = r[i] + r[j] - d
    touching = overlap > 0.0
    return Pairs(i[touching], j[touching], d[touching], overlap[touching])


def wall_overlaps(positions_m, radii_m, walls_m) -> np.ndarray:
    """(N, 6) overlap of each sphere with each wall (m; <= 0 where it does not touch)."""
    x, r = np.asarray(positions_m, dtype=float), np.asarray(radii_m, dtype=float)
    w = np.asarray(walls_m, dtype=float)
    out = np.empty((len(x), 6))
    for axis in range(3):
        out[:, 2 * axis] = r - (x[:, axis] - w[2 * axis])
        out[:, 2 * axis + 1] = r - (w[2 * axis + 1] - x[:, axis])
    return out


def contact_counts(positions_m, radii_m, walls_m) -> np.ndarray:
    """Each sphere's contacts: overlapping neighbours and walls it touches (centre closer than
    its radius to the wall plane)."""
    pairs = overlapping_pairs(positions_m, radii_m)
    counts = np.bincount(np.concatenate([pairs.i, pairs.j]), minlength=len(np.asarray(radii_m)))
    return counts + np.sum(wall_overlaps(positions_m, radii_m, walls_m) > 0.0, axis=1)


def largest_overlap(positions_m, radii_m) -> float:
    """The largest sphere-sphere overlap (m), 0 without contacts."""
    pairs = overlapping_pairs(positions_m, radii_m)
    return float(pairs.overlap_m.max()) if len(pairs) else 0.0
