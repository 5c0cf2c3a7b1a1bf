"""The demo case of ``flexitube demo`` (the README's main job): a garden hose that flutters.

The same hose as ``examples/garden_hose_flutter.toml`` at a resolution that runs in about a
minute on a 2-core machine (a test checks that the two agree on the physics).
"""

from __future__ import annotations

from flexitube.case.case import Case

DEMO_TOML = """\
title = "Garden hose fluttering (demo)"
description = \"\"\"
A 1 m rubber hose clamped at the tap, with water flowing out of its free end faster than
the critical flow speed of the clamped–free pipe (Païdoussis: u_cr ≈ 9.3 at β ≈ 0.5, here
about 4.3 m/s). A 1 mm bend is amplified into flutter that saturates in a limit cycle
(about 2.3 Hz, 0.27 m). Gravity is off (a hose lying on a frictionless table).
\"\"\"

[tube]
length = 1.0
inner_radius = 0.008
outer_radius = 0.011
youngs_modulus = 5.0e6
wall_density = 1200.0

[fluid]
density = 1000.0
speed = 6.0
ramp_time = 0.5

[boundary]
start = "clamped"
end = "free"

[initial]
perturbation = 0.001

[discretisation]
elements = 20

[integrator]
method = "implicit"
time_step = 0.002

[run]
duration = 12.0

[output]
every = 0.02
"""


def demo_case(*, elements: int | None = None, duration: float | None = None) -> Case:
    """The demo :class:`Case`, optionally with another number of elements or duration (s)."""
    case = Case.from_string(DEMO_TOML)
    if elements is not None:
        case = case.with_value("discretisation.elements", int(elements))
    if duration is not None:
        case = case.with_value("run.duration", float(duration))
    return case
