"""What the six-speed cases (cases/six_speed_transaxle.toml, six_speed_shifts.toml)
share: the speed pairs, which final drive each one runs through, and tooth ratios."""
from __future__ import annotations

SPEED_PAIRS = ("first", "second", "third", "fourth", "fifth", "sixth")
FINAL_DRIVE = {"first": "fd1", "second": "fd1", "third": "fd1", "fourth": "fd1", "fifth": "fd2", "sixth": "fd2"}
OUTPUT_SHAFT = {"fd1": "output1", "fd2": "output2"}


def tooth_ratio(case, mesh: str) -> float:
    """z_wheel / z_pinion of a mesh."""
    m = case.gearbox.mesh(mesh)
    return case.gearbox.gear(m.wheel).teeth / case.gearbox.gear(m.pinion).teeth
