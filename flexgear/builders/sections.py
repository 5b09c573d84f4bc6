"""Section channels: internal forces and nominal stresses at the case's ``[[section]]``
cuts, ``section/<name>/{torque, bending_moment, axial_force, shear_stress,
bending_stress, von_mises}``.

The resultants come from the discretization's ``section_map`` applied to the recorded
coordinates of the shaft's station nodes — and of its modal node when the map spans the
modal coordinates too: the equivalent model's (builders/shafts/segmented.py) from the
quasi-static beam between the stations, the modal model's (builders/shafts/modal.py)
from the elastic forces of the Tet10 elements before the cut on the cut surface,
with the displacements recovered from the Craig-Bampton coordinates. Nominal stresses
at the outer fibre of the solid or hollow circular section at the cut (outer diameter
D, bore d; Budynas & Nisbett, "Shigley's Mechanical Engineering Design", 10th ed.
2015, §3-12, §3-10, §5-5):

    J_p = π (D⁴ − d⁴) / 32,   I = J_p / 2,   A = π (D² − d²) / 4,
    τ = K_t,τ · T (D/2) / J_p            (torsion, signed as the torque)
    σ_b = K_t,σ · M (D/2) / I            (bending, M = |(M_x, M_y)|)
    σ_vm = √((σ_b + |N| / A)² + 3 τ²)    (von Mises at the fibre where bending and
                                          the axial stress add: the worst point)

with the section's stress-concentration factors K_t,τ (``torsion_factor``) and K_t,σ
(``bending_factor``). Transverse shear stress (zero at the outer fibre) is left out.
"""
from __future__ import annotations

import math

import numpy as np

from flexgear.builders.base import ChannelSpec

__all__ = ["section_channels", "section_stresses", "SECTION_MODELS"]

#: The models that write section channels (the modal model in its superelement
#: formulation; the rigid and torsional models and the ffrf formulation write none).
SECTION_MODELS = ("equivalent", "modal")


def section_stresses(torque, bending_moment, axial_force, outer_d: float, inner_d: float,
                     torsion_factor: float = 1.0, bending_factor: float = 1.0) -> dict[str, np.ndarray]:
    """τ, σ_b, σ_vm [Pa] of the module docstring from T [N·m], M [N·m] (≥ 0), N [N]."""
    polar = math.pi * (outer_d ** 4 - inner_d ** 4) / 32.0
    area = math.pi * (outer_d ** 2 - inner_d ** 2) / 4.0
    c = 0.5 * outer_d
    tau = torsion_factor * np.asarray(torque) * c / polar
    sigma_b = bending_factor * np.asarray(bending_moment) * c / (0.5 * polar)
    sigma = sigma_b + np.abs(np.asarray(axial_force)) / area
    return {"shear_stress": tau, "bending_stress": sigma_b, "von_mises": np.sqrt(sigma ** 2 + 3.0 * tau ** 2)}


def _bending(resultants: np.ndarray) -> np.ndarray:
    """|(M_x, M_y)| [N·m] of resultant rows [F_x, F_y, F_z, M_x, M_y, M_z]."""
    return np.hypot(resultants[:, 3], resultants[:, 4])


def section_channels(case, built, discretization) -> dict[str, ChannelSpec]:
    """The channels of every ``[[section]]`` of ``case`` for a built lumped model whose
    discretization has ``section_map`` (with each shaft's grounded bearings as the
    assembly built them, ``ShaftHandle.grounded``). Empty when it has none. A map
    wider than the station coordinates spans the shaft's modal node too (after the
    stations, as the bearing maps): the builder must record that node."""
    mapper = getattr(discretization, "section_map", None)
    if mapper is None:
        return {}
    out: dict[str, ChannelSpec] = {}
    for s in case.gearbox.sections:
        sn = built.handles.shafts[s.shaft]
        shaft = sn.shaft
        R = mapper(case, shaft, sn.stations, s.z_position, sn.grounded)
        nodes = list(sn.nodes) + ([sn.modal_node] if R.shape[1] > sn.node_kind.size * len(sn.nodes) else [])
        sec = shaft.section_at(min(max(s.z_position, shaft.start + 1e-9), shaft.end - 1e-9))

        def resultants(r, R=R, nodes=nodes):
            return np.hstack([r.q[n] for n in nodes]) @ R.T  # (samples, 6)

        def stress(r, key, R=R, nodes=nodes, sec=sec, s=s):
            f = resultants(r, R, nodes)
            return section_stresses(f[:, 5], _bending(f), f[:, 2], sec.outer_diameter,
                                    sec.inner_diameter, s.torsion_factor, s.bending_factor)[key]
        base = f"section/{s.name}"
        out[f"{base}/torque"] = ChannelSpec("N*m", lambda r, f=resultants: f(r)[:, 5],
                                            "internal torque M_z the shaft beyond the cut exerts on the part before it")
        out[f"{base}/bending_moment"] = ChannelSpec("N*m", lambda r, f=resultants: _bending(f(r)),
                                                    "internal bending moment |(M_x, M_y)| at the cut")
        out[f"{base}/axial_force"] = ChannelSpec("N", lambda r, f=resultants: f(r)[:, 2], "internal axial force")
        for key, what in (("shear_stress", "nominal torsional shear stress at the outer fibre (K_t,τ included)"),
                          ("bending_stress", "nominal bending stress at the outer fibre (K_t,σ included)"),
                          ("von_mises", "von Mises stress at the worst outer fibre")):
            out[f"{base}/{key}"] = ChannelSpec("Pa", lambda r, k=key, g=stress: g(r, k), what)
    return out
