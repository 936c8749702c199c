"""The quarter car: the first built-in model (front corner of the C-segment car).

Two masses on a vertical line (docs/physics.md §2.6–2.7):

- the sprung body (``m_s``, a quarter of the sprung mass, front) carried by the
  suspension: a linear spring with progressive bump and rebound stops (seed
  eq. 2, docs/physics.md §1.1), a bilinear damper with a fixed knee speed (§1.2) and
  Dahl damper friction (§1.3, model 2) in parallel;
- the wheel (``m_u``) on the tyre: a radial spring and damper with lift-off on
  the effective road of Schmeitz's tandem elliptical cams (§1.6, option 4), with
  rim contact (bottoming) for deep potholes.

States (one row per design), displacements from static equilibrium, z up::

    y = [z_body, v_body, z_wheel, v_wheel, friction_force]

Suspension travel (jounce, compression positive) from the design position is
``x = x_static + z_wheel - z_body``; its extension velocity is
``v = v_body - v_wheel`` (``v > 0`` rebound, as the damper law expects)::

    F_susp = F_preload + F_elastic(x) - F_damper(v) - F_friction     (up on the body)
    m_s a_body  =  F_susp - m_s g
    m_u a_wheel = -F_susp + F_tyre - m_u g
    dF_friction/dt = k0 v (1 - F_friction/F_c sign v)

with ``F_tyre = cos β · max(0, C_z ρ + c_z ρ̇) + k_bottom max(0, ρ - ρ_bottom)``,
``ρ = ρ_static + w(V t) - z_wheel`` and ``w``, ``tan β`` the effective road
height and slope, precomputed once per condition on a grid of half time steps.

Ride height: ``spring_preload`` is the spring force at the design position. By
default it equals the sprung weight, i.e. the spring seat is set so that every
design rests at the design position with its test load (the usual assumption
when spring rates are optimised). A different preload (or mass) makes the car
settle elsewhere; the static travel is then solved per design with the
nonlinear law, bump stop included (vectorised Newton).

Random road: the same cams filter the ISO 8608 profile (left track); the
profile is faded in over the first metres so the run starts from rest, and the
start is discarded.

Layout: fixed data in ``parameters``, the batched equations and statics in
``equations``, road inputs in ``roads``, linearised modes in ``modes``, the
model (variables, conditions, indexes) in ``model``.
"""

from .equations import Designs, QuarterCarProblem, QuarterCarRHS, RoadTable, elastic_force, static_travel
from .model import QuarterCar
from .modes import QuarterCarModes, linearised_modes
from .parameters import EQUATIONS_VERSION, STATE_NAMES, QuarterCarParameters
from .roads import road_table

__all__ = [
    "QuarterCar", "QuarterCarParameters", "QuarterCarModes", "QuarterCarProblem", "STATE_NAMES",
    "EQUATIONS_VERSION", "Designs", "RoadTable", "QuarterCarRHS", "elastic_force", "static_travel",
    "linearised_modes", "road_table",
]
