"""Tooth contact laws of the two lumped builders, from the case's gear data.

rigid: IMPACT (Hertz K δ^e with damping ramped over the penetration depth, seed 003,
physics.md §3). equivalent: linear mesh stiffness from tooth bending (Castigliano,
both teeth) in series with Hertz (physics.md §1), or ISO 6336 (§2), or a number,
time-varying with the mesh phase (§5) and damped with c = 2ζ√(k m_e) (§5).
"""
from __future__ import annotations


from flexgear.builders.parts.gear_mesh import ContactLaw
from flexgear.model.case import Case
from flexgear.model.gearbox import GearMesh
from flexgear.physics.gear_geometry import overlap_ratio, transverse_contact_ratio, working_centre_distance
from flexgear.physics.mesh_law import mesh_damping, mesh_stiffness_harmonics
from flexgear.physics.tooth_stiffness import (castigliano_mesh_stiffness, hertz_impact_stiffness,
                                              iso6336_single_pair_stiffness)

DOUBLE_PAIR_RATIO = 1.75  # k2 / k1, physics.md §5: mean then equals ISO c_γα b
N_HARMONICS = 5


def impact_law(case: Case, mesh: GearMesh) -> ContactLaw:
    """IMPACT law; K from the mesh's [mesh.impact] or from the geometry (§3)."""
    from flexgear.builders.assembly import gear_geometry  # local: avoids an import cycle
    gb = case.gearbox
    gp, gw = gb.gear(mesh.pinion), gb.gear(mesh.wheel)
    p = mesh.impact
    k = p.stiffness
    if k is None:
        geo = gear_geometry(gp)
        k = hertz_impact_stiffness(gp.material.youngs_modulus, gp.material.poisson_ratio,
                                   gw.material.youngs_modulus, gw.material.poisson_ratio,
                                   gp.pitch_radius, gw.pitch_radius, geo.transverse_pressure_angle,
                                   geo.base_helix_angle)
    return ContactLaw(kind="impact", backlash=mesh.backlash, stiffness=float(k), exponent=p.exponent,
                      max_damping=p.max_damping, penetration_depth=p.penetration_depth,
                      pinion_teeth=gp.teeth, transmission_error=mesh.transmission_error)


def single_pair_stiffness(case: Case, mesh: GearMesh) -> tuple[float, float]:
    """(k1 single-pair [N/m], ε_α) for the linear models."""
    from flexgear.builders.assembly import gear_geometry
    gb = case.gearbox
    gp, gw = gb.gear(mesh.pinion), gb.gear(mesh.wheel)
    geo_p, geo_w = gear_geometry(gp), gear_geometry(gw)
    a_w, alpha_wt = working_centre_distance(geo_p, geo_w)
    eps_a = transverse_contact_ratio(geo_p, geo_w, a_w, alpha_wt)
    b = min(gp.face_width, gw.face_width)
    if mesh.stiffness == "castigliano":
        k1 = castigliano_mesh_stiffness(geo_p, geo_w, b, gp.material.youngs_modulus, gp.material.poisson_ratio,
                                        gw.material.youngs_modulus, gw.material.poisson_ratio)
    elif mesh.stiffness == "iso6336":
        k1 = iso6336_single_pair_stiffness(geo_p.virtual_teeth, geo_w.virtual_teeth, gp.profile_shift,
                                           gw.profile_shift, gp.helix_angle) * b
    else:  # a number: the mean mesh stiffness
        d = min(max(eps_a - 1.0, 0.0), 1.0)
        k1 = float(mesh.stiffness) / (1.0 + d * (DOUBLE_PAIR_RATIO - 1.0))
    return k1, eps_a


def linear_law(case: Case, mesh: GearMesh) -> ContactLaw:
    """Linear two-flank law with k(φ) of physics.md §5 and damping ratio ζ."""
    if mesh.stiffness == "hertz":
        return impact_law(case, mesh)
    gb = case.gearbox
    gp, gw = gb.gear(mesh.pinion), gb.gear(mesh.wheel)
    k1, eps_a = single_pair_stiffness(case, mesh)
    eps_b = overlap_ratio(min(gp.face_width, gw.face_width), gp.helix_angle, gp.normal_module)
    k_mean, amps, phases = mesh_stiffness_harmonics(k1, DOUBLE_PAIR_RATIO * k1, eps_a, eps_b, N_HARMONICS)
    harmonics = tuple((float(a), float(p)) for a, p in zip(amps, phases)) if mesh.time_varying else ()
    from flexgear.builders.assembly import gear_geometry
    rbp, rbw = gear_geometry(gp).base_radius, gear_geometry(gw).base_radius
    if mesh.damping is not None:  # given in N·s/m (seed 001 Table 1)
        c = mesh.damping
    else:
        c = mesh_damping(mesh.damping_ratio, k_mean, gp.polar_inertia, gw.polar_inertia, rbp, rbw)
    return ContactLaw(kind="linear", backlash=mesh.backlash, stiffness=float(k_mean), damping=float(c),
                      pinion_teeth=gp.teeth, harmonics=harmonics, transmission_error=mesh.transmission_error)
