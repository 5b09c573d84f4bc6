"""The housing's own natural modes: free-free, and on its mounts (the gearbox not attached).

Method: the undamped generalized eigenproblem K φ = ω² M φ of the housing's reduced
model (:class:`~flexgear.builders.parts.housing_support.ReducedHousing`), f = ω / 2π:

* **free** — K, M as reduced, no mounts. For the Craig-Bampton box (R. R. Craig and
  M. C. C. Bampton, "Coupling of substructures for dynamic analyses", AIAA J. 6(7),
  1968, 1313–1319; flexgear/housing/reduction.py) these are the reduced free-free
  modes: six rigid-body modes at (numerically) 0 Hz, then the elastic ones, each an
  upper bound of the full finite-element model's (Rayleigh-Ritz). The rigid-body
  modes are counted and left out of the list: an eigenvalue λ ≤
  :data:`NEAR_ZERO_RTOL` × λ_max (λ_max the free problem's largest) is one. A rigid
  housing (M = diag(m I, J_c), K = 0: every λ = 0) has only the six rigid-body modes.
* **mounted** — K + Σ_m S_mᵀ k_m S_m, the mounts' 6 × 6 springs to ground at their
  interface points (the very matrix the simulation uses:
  :meth:`ReducedHousing.mount_matrices`), the bearings' springs left out (the
  shafts are not attached).

Range: the box's lists stop below its fixed-interface cutoff
(:func:`~flexgear.housing.reduction.cutoff_for_band` of the case's ``band_hz``);
below ``band_hz`` (a quarter of the cutoff) the reduced free-free frequencies are
within 0.5 % of the full FE model's (measured, flexgear/housing/reduction.py),
between the band and the cutoff they are upper bounds, a few per cent high.

These modes are not coupled to the gearbox's: :func:`~flexgear.analysis.modes.system_modes`
holds the bearings on the housing as their springs to ground (the housing's
coordinates are not in its matrices).

:func:`write_housing_mode_shapes` writes the box's free and mounted modes as VTU
files (Tet10 mesh, one displacement vector per mode, for ParaView), the nodal
displacements u = Φ q_h recovered from the reduced coordinates with the
reduction's nodal shapes Φ (:func:`~flexgear.housing.reduction.expanded_modes`).
"""
from __future__ import annotations

import logging
import math
import os
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import scipy.linalg

from flexgear.model.housing import FE_KINDS

__all__ = ["NEAR_ZERO_RTOL", "RIGID_BODY_MODES", "HousingModes", "housing_modes", "reduced_housing_modes",
           "write_housing_mode_shapes", "FREE_VTU", "MOUNTED_VTU"]

log = logging.getLogger(__name__)

#: An eigenvalue λ ≤ this × λ_max is a rigid-body mode (f ≤ 1e-4 f_max; the dense
#: solver's round-off on λ is ~ 1e-16 λ_max).
NEAR_ZERO_RTOL = 1e-8
#: Rigid-body modes of a free body in space.
RIGID_BODY_MODES = 6
#: The VTU files of :func:`write_housing_mode_shapes`.
FREE_VTU, MOUNTED_VTU = "modes_housing_free.vtu", "modes_housing_mounted.vtu"
_DEFAULT = object()  # the cache directory of box_housing_from_case


@dataclass(frozen=True)
class HousingModes:
    """The housing's natural frequencies [Hz], lowest first (module docstring).

    kind : the case's housing kind; coordinates : size of its reduced model;
    free_hz : elastic free-free modes (rigid-body modes left out);
    rigid_body_modes : how many free modes were found at ~0 Hz (6 for a free body);
    mounted_hz : on the mounts' springs to ground, no gearbox;
    cutoff_hz : the lists stop below it (box: the fixed-interface cutoff; rigid: None);
    band_hz : below it the box's free modes are within 0.5 % of the full FE model's.
    """

    kind: str
    coordinates: int
    free_hz: tuple[float, ...]
    rigid_body_modes: int
    mounted_hz: tuple[float, ...]
    cutoff_hz: float | None = None
    band_hz: float | None = None
    files: tuple[str, ...] = field(default=(), compare=False)

    def as_dict(self) -> dict:
        return {"kind": self.kind, "coordinates": self.coordinates, "free_hz": list(self.free_hz),
                "rigid_body_modes": self.rigid_body_modes, "mounted_hz": list(self.mounted_hz),
                "cutoff_hz": self.cutoff_hz, "band_hz": self.band_hz,
                "note": "free: no mounts, rigid-body modes left out; mounted: on the mounts' springs to "
                        "ground, the gearbox not attached; not coupled into the system modes"}


def _eig(K: np.ndarray, M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """All eigenvalues λ = ω² (ascending) and M-normalised eigenvectors of K φ = λ M φ."""
    K, M = np.asarray(K, float), np.asarray(M, float)
    return scipy.linalg.eigh(0.5 * (K + K.T), 0.5 * (M + M.T))


def _hz(lam: np.ndarray) -> np.ndarray:
    return np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * math.pi)


def _selection(lam_free: np.ndarray, lam_mounted: np.ndarray, n: int, below_hz: float | None):
    """(indices of the listed free modes, rigid-body count, indices of the listed mounted modes)."""
    rigid = lam_free <= NEAR_ZERO_RTOL * float(np.abs(lam_free).max(initial=0.0))  # K = 0: all (λ = 0 exactly)
    limit = math.inf if below_hz is None else (2.0 * math.pi * below_hz) ** 2
    free = np.flatnonzero(~rigid & (lam_free < limit))[:n]
    mounted = np.flatnonzero(lam_mounted < limit)[:n]
    return free, int(rigid.sum()), mounted


def reduced_housing_modes(reduced, n: int = 20, below_hz: float | None = None):
    """(free_hz, rigid-body count, mounted_hz) of a
    :class:`~flexgear.builders.parts.housing_support.ReducedHousing` (module
    docstring): at most ``n`` of each, those below ``below_hz`` [Hz] (None: all)."""
    M, K = np.asarray(reduced.mass, float), np.asarray(reduced.stiffness, float)
    lam_free = _eig(K, M)[0]
    lam_mounted = _eig(K + reduced.mount_matrices()[0], M)[0]
    free, n_rigid, mounted = _selection(lam_free, lam_mounted, int(n), below_hz)
    return _hz(lam_free[free]), n_rigid, _hz(lam_mounted[mounted])


def _check_n(n) -> int:
    if int(n) != n or n < 1:
        raise ValueError(f"n must be a whole number >= 1, got {n!r}")
    return int(n)


def _result(case, reduced, n: int) -> HousingModes:
    h = case.housing
    cutoff = band = None
    if h.kind in FE_KINDS:
        from flexgear.housing.reduction import cutoff_for_band
        cutoff, band = cutoff_for_band(h.band), float(h.band)
    free, n_rigid, mounted = reduced_housing_modes(reduced, n, cutoff)
    if n_rigid != RIGID_BODY_MODES:
        log.warning("housing: %d free modes at ~0 Hz, expected %d (rigid-body modes)", n_rigid, RIGID_BODY_MODES)
    return HousingModes(kind=h.kind, coordinates=reduced.n, free_hz=tuple(float(f) for f in free),
                        rigid_body_modes=n_rigid, mounted_hz=tuple(float(f) for f in mounted),
                        cutoff_hz=cutoff, band_hz=band)


def _cache(cache_dir) -> dict:
    return {} if cache_dir is _DEFAULT else {"cache_dir": cache_dir}


def housing_modes(case, n: int = 20, cache_dir: str | os.PathLike | None = _DEFAULT) -> HousingModes:
    """The free and mounted modes of the case's ``[housing]`` (module docstring), at
    most ``n`` of each. Kind "rigid": the rigid body on its mounts
    (:func:`~flexgear.builders.parts.housing_support.housing_from_case`); kind
    "box" / "mesh_file": the Craig-Bampton FE housing (:func:`~flexgear.housing.from_case.box_housing_from_case`,
    cached in ``cache_dir``, default its own; None: no cache)."""
    n = _check_n(n)
    h = case.housing
    if h is None:
        raise ValueError("the case has no [housing]")
    if h.kind == "rigid":
        from flexgear.builders.parts.housing_support import housing_from_case
        reduced = housing_from_case(case)
    elif h.kind in FE_KINDS:
        from flexgear.housing.from_case import box_housing_from_case
        reduced = box_housing_from_case(case, **_cache(cache_dir))
    else:
        raise ValueError(f"housing.kind {h.kind!r}: no modes for it")
    return _result(case, reduced, n)


def write_housing_mode_shapes(case, folder: str | os.PathLike, n: int = 20,
                              cache_dir: str | os.PathLike | None = _DEFAULT) -> HousingModes:
    """Write the box housing's listed free and mounted modes into ``folder`` as
    :data:`FREE_VTU` and :data:`MOUNTED_VTU` (point data ``free_<k>_<hz>Hz``,
    ``mounted_<k>_<hz>Hz``: displacement vectors scaled to a largest nodal
    magnitude of 1; ParaView: *Warp By Vector*), atomically
    (:func:`~flexgear.housing.reduction.write_modes_vtu`).

    Runs the reduction again for its nodal shapes
    (:func:`~flexgear.housing.from_case.box_housing_with_shapes`) and returns the
    :class:`HousingModes` of that reduction (``files``: the two paths), which are
    the frequencies in the files' array names."""
    from flexgear.housing.from_case import box_housing_with_shapes
    from flexgear.housing.reduction import expanded_modes, mode_fields, write_modes_vtu
    n = _check_n(n)
    if case.housing is None or case.housing.kind not in FE_KINDS:
        raise ValueError("housing mode shapes need a finite-element [housing] (kind \"box\" or \"mesh_file\")")
    mesh, reduced, shapes = box_housing_with_shapes(case, **_cache(cache_dir))
    modes = _result(case, reduced, n)
    M, K = np.asarray(reduced.mass, float), np.asarray(reduced.stiffness, float)
    folder = Path(folder)
    files = []
    for name, stiffness, skip, count in (
            (FREE_VTU, K, modes.rigid_body_modes, len(modes.free_hz)),
            (MOUNTED_VTU, K + reduced.mount_matrices()[0], 0, len(modes.mounted_hz))):
        hz, u = expanded_modes(stiffness, M, shapes, max(skip + count, 1))
        prefix = name.split("_")[-1].removesuffix(".vtu")
        fields = mode_fields(hz[skip:skip + count], u[skip:skip + count], prefix=prefix)
        files.append(write_modes_vtu(folder / name, mesh, fields))
    return replace(modes, files=tuple(str(p) for p in files))
