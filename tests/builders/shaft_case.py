"""TOML text of a steel shaft for the small test cases of tests/builders (the
material of every shipped case: E = 210 GPa, ν = 0.3, ρ = 7850 kg/m³)."""


def steel_shaft(name: str, length_mm: float, outer_d_mm: float, inner_d_mm: float = 0.0) -> str:
    """``[[material]] steel`` and one ``[[shaft]]`` of one section, from z = 0."""
    bore = f", inner_d_mm = {inner_d_mm}" if inner_d_mm else ""
    return f"""[[material]]
name = "steel"
youngs_modulus_GPa = 210.0
poisson_ratio = 0.3
density_kg_m3 = 7850.0
[[shaft]]
name = "{name}"
position_mm = [0.0, 0.0]
start_mm = 0.0
material = "steel"
sections = [{{ length_mm = {length_mm}, outer_d_mm = {outer_d_mm}{bore} }}]
"""
