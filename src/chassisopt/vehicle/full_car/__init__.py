"""Full-vehicle ride model (docs/physics.md §2): a 3-D rigid-body car on the seed paper's ride events.

Structure (``assembly``): body with 6 DOF; McPherson front corners with wheel-centre
vertical, longitudinal and lateral motion and wheel spin, the knuckle pivoting
about the strut top, a massless L-shaped lower control arm on its front and rear
bushings (plan-view yaw condensed to a first-order state); rear trailing arms
(wheel-centre x, z, arm pitch, wheel spin) pivoting on bushings in a rear
subframe (x, z, pitch, roll) that sits on four mounts; springs with bump and
rebound stops, front and rear anti-roll bars (``ReferenceCar.front_anti_roll_bar``,
``rear_anti_roll_bar``), three-parameter dampers with Dahl friction, Kelvin–Voigt rubber;
tyres on Schmeitz's tandem-cam effective road with lift-off, rim contact,
relaxed longitudinal slip from wheel spin (load-dependent, friction-limited, none off the
road) and relaxed cornering force; braking events in a decelerating frame with the brake
torque split and an anti-lock slip limit; an optional hydro-bush (frequency-dependent
rate and damping) in the lower arms' rear bushings.
64 states per design, integrated for a whole batch of designs at once
(``equations``), from the static equilibrium of every design. Events in
``events``, indexes and the noise synthesis in ``indexes``, the model in ``model``.
"""

from .assembly import COORDINATES, ELEMENTS, NOISE_PATHS, WHEELS, Assembly, assemble
from .equations import (N_STATES, STATE_NAMES, Braking, Designs, FullCarRHS, RoadTable, braking_equilibrium,
                        longitudinal_tyre_data, static_equilibrium)
from .events import road_table
from .indexes import NoiseTransferFunctions, load_noise_transfer_functions, noise_force_index, sound_pressure
from .model import CONDITIONS, FullCarParameters, FullCarProblem, FullCarRide, variables
from .modes import FullCarModes, linearised_modes, roll_stiffness, seven_dof_frequencies

__all__ = [
    "COORDINATES", "ELEMENTS", "NOISE_PATHS", "WHEELS", "Assembly", "assemble",
    "N_STATES", "STATE_NAMES", "Braking", "Designs", "FullCarRHS", "RoadTable", "braking_equilibrium",
    "longitudinal_tyre_data", "static_equilibrium",
    "road_table", "NoiseTransferFunctions", "load_noise_transfer_functions", "noise_force_index", "sound_pressure",
    "CONDITIONS", "FullCarParameters", "FullCarProblem", "FullCarRide", "variables",
    "FullCarModes", "linearised_modes", "roll_stiffness", "seven_dof_frequencies",
]
