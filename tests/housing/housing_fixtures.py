"""The housings and material of tests/housing (no gmsh at import)."""
from __future__ import annotations

import math

from flexgear.housing.geometry import Boss, BoxHousing, Foot
from flexgear.model.gearbox import Material

STEEL = Material("steel", youngs_modulus=210e9, poisson_ratio=0.3, density=7850.0)
WALL = 0.006


def small_housing(wall: float = WALL, centre=(0.0, 0.0, 0.0)) -> BoxHousing:
    """0.20 × 0.16 × 0.12 m steel box centred at ``centre``: a protruding boss on z−,
    one coaxial on z+, a plain bore in the x+ wall, two feet on y−."""
    x, y, z = centre
    return BoxHousing(
        (0.2, 0.16, 0.12), wall, STEEL,
        (Boss("a", "z-", (x, y + 0.01), 0.04, 0.07, 0.02, 0.005),
         Boss("b", "z+", (x, y + 0.01), 0.04, 0.07, 0.02),
         Boss("c", "x+", (y, z), 0.03, 0.05, wall)),
        (Foot("f1", "y-", (x - 0.06, z), (0.05, 0.08), 0.01, stiffness=(1e8,) * 3 + (1e5,) * 3),
         Foot("f2", "y-", (x + 0.06, z), (0.05, 0.08), 0.01)),
        centre=centre,
    )


def exact_volume(h: BoxHousing) -> float:
    """Volume of the housing solid [m³]: the hollow box, plus each boss's cylinder
    outside the wall, minus each bore, plus each foot's block outside its wall."""
    (lx, ly, lz), t = h.size, h.wall_thickness
    v = lx * ly * lz - (lx - 2 * t) * (ly - 2 * t) * (lz - 2 * t)
    for b in h.bosses:
        R, r = 0.5 * b.outer_diameter, 0.5 * b.bore_diameter
        v += math.pi * R * R * (b.length - t) - math.pi * r * r * b.length
    for f in h.feet:
        v += f.size[0] * f.size[1] * f.height
    return v
