"""Handling model: the ISO 7401 J-turn (step steer) of the C-segment car (docs/physics.md §3).

A nonlinear lateral-yaw-roll model at constant forward speed ``V``, four wheels
with per-wheel load transfer and Magic Formula tyres with first-order
relaxation, driven by the ride model's 36 body-suspension design variables
(:func:`chassisopt.vehicle.full_car.variables`) on the ride model's vehicle
(:class:`~chassisopt.vehicle.reference_car.ReferenceCar`), so that one design is
one car in both.

States (one row per design), ISO 8855 axes (x forward, y left, z up; roll
positive when the left side goes up)::

    y = [v_y, r, φ, φ̇, δ_rw, α'_FL, α'_FR, α'_RL, α'_RR]

Equations (docs/physics.md §3.1), with ``A = v̇_y + V r`` the lateral acceleration of
the centre of gravity, ``m_s``, ``h_s`` the sprung mass and its height above
the roll axis, ``I_xr = I_xs + m_s h_s²``::

    m A - m_s h_s φ̈          = Σ F_y,i cos δ_i
    I_xr φ̈ - m_s h_s A       = M_susp(φ, φ̇) + m_s g h_s sin φ
    I_z ṙ                    = Σ x_i F_y,i cos δ_i + y_i F_y,i sin δ_i
    τ_s δ̇_rw + δ_rw          = δ_H(t) / i_s                             (steering lag)
    σ_i α̇'_i + V_x,i α'_i    = V_x,i α_i                                (tyre relaxation)
    α_i = δ_i - atan((v_y + x_i r) / (V - y_i r))

Suspension, per wheel at ``y_i = ±t/2``: the jounce ``-y_i φ`` loads the spring
with its bump and rebound stops (seed eq. 2, docs/physics.md §1.1), the extension speed
``y_i φ̇`` the bilinear damper (§1.2), and the car's anti-roll bar
(``ReferenceCar.front_anti_roll_bar``, ``rear_anti_roll_bar``, the same bars as in
the ride model) adds ``-y_i K_arb φ / (t²/2)``; their sum ``F_susp,i`` gives the roll moment
``M_susp = Σ y_i F_susp,i`` and the wheel load

    F_z,i = F_z,static,i + F_susp,i - (2 y_i / t) (F_y,axle h_rc + m_u,axle A h_wc) / t

(roll-centre and unsprung-mass load transfer; the outer wheel gains), with
``F_y,axle`` and ``A ≈ Σ F_y / m`` from the tyre forces at the loads without it
(one fixed-point pass: the load sensitivity changes the transfer by a few
newtons). The tyre force is ``F_y,i = F_y0,ISO(-α'_i, F_z,i)`` on the left and
``-F_y0,ISO(α'_i, F_z,i)`` on the mirrored right-hand tyres, with the
conicity/ply-steer shifts left out (docs/physics.md §3.2), so that the car is
left-right symmetric; its relaxation length
``σ_i = σ_α(F_z,i) + |K_yα(F_z,i)| / k_y,i`` adds the suspension's lateral
compliance ``1/k_y`` at the wheel (§3.3).

Elastokinematics (§3.3):

- front: ``δ_i = δ_rw - c_s (F_y,FL + F_y,FR) - u_F,i / l_F - u_R,i / l_R - ε_f φ``:
  steering-system compliance under the axle's aligning torque, plus the toe
  change of the lower arm, whose front and rear bushings (design variables
  ``lca_front_bushing_y_*``, ``lca_rear_bushing_y_*``, progressive law) take the
  shares ``s_F`` and ``1 - s_F`` of the wheel's lateral force and deflect by
  ``u_F,i``, ``u_R,i``; ``l_F``, ``l_R`` are the compliance-steer lever arms;
- rear: ``δ_r = -ψ_sf - ε_r φ``: the rear axle's lateral force acts ``e_r``
  behind the elastic centre of the rear subframe, whose yaw ``ψ_sf`` the four
  mounts' x laws (``subframe_front_mount_x_*``, ``subframe_rear_mount_x_*``, at
  ``±y_m``) resist: ``2 y_m (F_x,front(ψ y_m) + F_x,rear(ψ y_m)) = e_r F_y,rear``;
- roll steer ``ε_f``, ``ε_r`` (positive ε_f, negative ε_r understeer).

The nonlinear laws are inverted by a fixed number of Newton steps from the
linear solution (monotone for these convex laws), so a row's result does not
depend on the batch.

The J-turn (``jturn_100``): 100 km/h, a ramp of the handwheel from 0 to 90° in
``steering_rise_time``; the time origin is the instant the handwheel reaches
50 % (ISO 7401). Indexes (:func:`step_response_metrics`): the steady state is
the mean over the last ``steady_window`` seconds, once the run has settled
(every signal within ``settle_tolerance`` of it over the last
``settle_window``); D50 and the 90 % response time are linearly interpolated
crossings. A run that does not settle (limit cycle, slow drift), spins
(|β| beyond ``spin_sideslip_limit``) or diverges is a failed row saying so.

Variables that change nothing here (``lca_*_bushing_x_*``, ``subframe_*_mount_z_*``)
are kept in the space, so that the handling and ride models share one design.

Layout: fixed data in ``parameters``, the batched equations in ``equations``,
the indexes and ISO 7401 metrics in ``metrics``, the model (linear gains,
simulation, evaluation) in ``model``.
"""

from .equations import Designs, HandlingRHS
from .metrics import JTURN_INDEXES, step_response_metrics
from .model import Handling, JTurnResponse, LinearGains
from .parameters import EQUATIONS_VERSION, STATE_NAMES, HandlingParameters

__all__ = [
    "Handling",
    "HandlingParameters",
    "JTurnResponse",
    "LinearGains",
    "step_response_metrics",
    "STATE_NAMES",
    "JTURN_INDEXES",
    "EQUATIONS_VERSION",
    "Designs",
    "HandlingRHS",
]
