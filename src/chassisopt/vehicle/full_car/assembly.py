"""Geometry and assembly of the full-car ride model: coordinates, hard points, connector matrix.

Every connector (spring, damper, bushing, anti-roll bar, tyre) has a deflection that is a
*linear* function of the generalised coordinates (small displacements about the
design position, docs/physics.md §2.2 item 1)::

    δ = B p            p = (q, ψ_arm)  of shape (n_designs, 24)
    Q = -f B[:, :22]   generalised forces from the element forces f (δ-sense)

``B`` depends on the geometry only, never on the design, so one matrix serves
every design of a batch: two shared matrix products a right-hand-side call.

Generalised coordinates ``q`` (22, displacements from the design position, absolute):

=====  ==========================================================================
0-5    body x, y, z (m) at its CG, roll φ, pitch θ (nose down +), yaw ψ (rad)
6-11   front knuckle/wheel centre, left then right: z, x, y (m)
12-17  rear trailing arm, left then right: wheel-centre x, z (m), arm pitch β (rad)
18-21  rear subframe x, z (m) at its CG, pitch θ_sf, roll φ_sf (rad)
=====  ==========================================================================

and the two massless lower control arms' plan-view yaw about their ball joint,
``ψ_arm`` (22-23), first-order states (docs/physics.md §2.2 item 4: the arm's
translations follow the ball joint L; its yaw obeys moment balance of its two
bushings, elastic and Kelvin–Voigt). The knuckle pivots about the strut top T,
so L moves by ``λ_L`` times the wheel centre relative to T, ``λ_L = (h_T - h_L)/(h_T - h_W)``.
The rear arms and the subframe follow the body in y, yaw (and the arms in
roll); the arms' pivot loads pass through their bushings into the subframe,
which sits on its four mounts. Every rigid motion of the whole car leaves all
internal connectors undeflected (checked by the tests).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..reference_car import BUSHINGS, ReferenceCar

__all__ = ["Assembly", "COORDINATES", "ELEMENTS", "NOISE_PATHS", "WHEELS", "assemble"]

COORDINATES = (
    "body_x", "body_y", "body_z", "body_roll", "body_pitch", "body_yaw",
    "fl_z", "fl_x", "fl_y", "fr_z", "fr_x", "fr_y",
    "rl_x", "rl_z", "rl_pitch", "rr_x", "rr_z", "rr_pitch",
    "subframe_x", "subframe_z", "subframe_pitch", "subframe_roll",
)
N_Q = len(COORDINATES)
WHEELS = ("fl", "fr", "rl", "rr")
SIDES = ("left", "right")

# element groups, in the order of the rows of B
_SUSPENSION = tuple(f"{w}_suspension" for w in WHEELS)
_BUSHINGS = tuple(f"{b}_{s}" for s in SIDES for b in BUSHINGS)
_PIVOTS = tuple(f"rear_arm_pivot_{a}_{s}" for s in SIDES for a in ("x", "z"))
_TYRE_Z = tuple(f"{w}_tyre_z" for w in WHEELS)
_TYRE_X = tuple(f"{w}_tyre_x" for w in WHEELS)
_TYRE_Y = tuple(f"{w}_tyre_y" for w in WHEELS)
_ANTI_ROLL_BARS = ("front_anti_roll_bar", "rear_anti_roll_bar")
ELEMENTS = _SUSPENSION + _BUSHINGS + _PIVOTS + _TYRE_Z + _TYRE_X + _TYRE_Y + _ANTI_ROLL_BARS
SUSPENSION = slice(0, 4)
BUSHING = slice(4, 20)
PIVOT = slice(20, 24)
TYRE_Z = slice(24, 28)
TYRE_X = slice(28, 32)
TYRE_Y = slice(32, 36)
#: deflection u = δ_left - δ_right of the axle's two suspension rows (wheel-equivalent jounce, m)
ANTI_ROLL_BAR = slice(36, 38)

#: Body attachment forces of the transfer-path noise synthesis (docs/physics.md §2.5), 22 paths. The anti-roll
#: bars' body reactions are not among them (docs/physics.md §2.5 lists none): their element forces carry no weight
#: in :attr:`Assembly.noise_paths`.
NOISE_PATHS = (
    tuple(f"strut_top_{a}_{s}" for s in SIDES for a in ("x", "z"))
    + tuple(f"{b}_{s}" for s in SIDES for b in BUSHINGS[:4])
    + tuple(f"rear_spring_seat_z_{s}" for s in SIDES)
    + tuple(f"{b}_{s}" for s in SIDES for b in BUSHINGS[4:])
)


@dataclass(frozen=True)
class Assembly:
    """The car's linear kinematics and masses (shared by every design).

    Attributes
    ----------
    B : ndarray of shape (38, 24)
        Element deflections per coordinate (rows :data:`ELEMENTS`, columns q then ψ_arm).
    mass : ndarray of shape (22,)
        Diagonal generalised mass, kg or kg·m².
    gravity_force : ndarray of shape (22,)
        Generalised gravity force, N or N·m.
    preload : ndarray of shape (4,)
        Wheel-equivalent spring force at the design position, N (FL, FR, RL, RR).
    static_wheel_load : ndarray of shape (4,)
        Reference static tyre loads, N.
    static_tyre_deflection : ndarray of shape (4,)
        Tyre deflection at the design position, m.
    arm_yaw : ndarray of shape (16, 2)
        ``∂δ/∂ψ_arm`` of the bushing elements (the ψ columns of B's bushing rows).
    noise_paths : ndarray of shape (38, 22)
        Body attachment force of each noise path as a combination of the element forces.
    seat : ndarray of shape (3,)
        Seat point relative to the body CG, m.
    body_cg : ndarray of shape (3,)
        Body CG in the car frame (x from the front axle, z from the ground), m.
    lever_ratio : float
        ``λ_L`` of the McPherson knuckle, -.
    longitudinal : ndarray of shape (22,)
        1 on the fore-aft coordinates (body, wheel centres, subframe), 0 elsewhere: where a
        d'Alembert force ``m a`` of a decelerating frame acts.
    brake_reaction : ndarray of shape (22, 4)
        Generalised force per N·m of brake torque on each wheel (FL, FR, RL, RR): the
        reaction on the McPherson knuckle, which turns in side view about the strut top T
        (``-T / (h_T - h_W)`` on the wheel centre, ``+T / (h_T - h_W)`` on the body at T),
        and on the trailing arm's pitch.
    """

    B: np.ndarray
    mass: np.ndarray
    gravity_force: np.ndarray
    preload: np.ndarray
    static_wheel_load: np.ndarray
    static_tyre_deflection: np.ndarray
    arm_yaw: np.ndarray
    noise_paths: np.ndarray
    seat: np.ndarray
    body_cg: np.ndarray
    subframe_cg: np.ndarray
    wheel_centres: np.ndarray
    lever_ratio: float
    longitudinal: np.ndarray
    brake_reaction: np.ndarray


def _col(name: str) -> int:
    return COORDINATES.index(name)


class _Kinematics:
    """Rows (3 x 24: Δx, Δy, Δz) of point displacements of each part."""

    def __init__(self, body_cg: np.ndarray, subframe_cg: np.ndarray, wheel_centres: dict[str, np.ndarray],
                 lever: float, strut_tops: dict[str, np.ndarray], ball_joints: dict[str, np.ndarray]) -> None:
        self.c = body_cg
        self.s = subframe_cg
        self.w = wheel_centres
        self.lever = lever
        self.tops = strut_tops
        self.joints = ball_joints

    def body(self, p: np.ndarray) -> np.ndarray:
        r = p - self.c
        J = np.zeros((3, 24))
        J[0, _col("body_x")], J[1, _col("body_y")], J[2, _col("body_z")] = 1.0, 1.0, 1.0
        # Δx = θ z - ψ y ; Δy = ψ x - φ z ; Δz = φ y - θ x   (docs/physics.md §2.2 item 1)
        J[0, _col("body_pitch")], J[0, _col("body_yaw")] = r[2], -r[1]
        J[1, _col("body_yaw")], J[1, _col("body_roll")] = r[0], -r[2]
        J[2, _col("body_roll")], J[2, _col("body_pitch")] = r[1], -r[0]
        return J

    def subframe(self, p: np.ndarray) -> np.ndarray:
        r = p - self.s
        J = np.zeros((3, 24))
        J[1] = self.body(p)[1]  # laterally the subframe follows the body
        J[0, _col("subframe_x")], J[0, _col("subframe_pitch")] = 1.0, r[2]
        J[0, _col("body_yaw")] = -r[1]  # and in yaw
        J[2, _col("subframe_z")], J[2, _col("subframe_roll")], J[2, _col("subframe_pitch")] = 1.0, r[1], -r[0]
        return J

    def rear_arm(self, side: str, p: np.ndarray) -> np.ndarray:
        w = "rl" if side == "left" else "rr"
        r = p - self.w[w]
        J = np.zeros((3, 24))
        J[1] = self.body(p)[1]
        J[0, _col(f"{w}_x")], J[0, _col(f"{w}_pitch")], J[0, _col("body_yaw")] = 1.0, r[2], -r[1]
        J[2, _col(f"{w}_z")], J[2, _col(f"{w}_pitch")], J[2, _col("body_roll")] = 1.0, -r[0], r[1]
        return J

    def front_wheel(self, side: str) -> np.ndarray:
        w = "fl" if side == "left" else "fr"
        J = np.zeros((3, 24))
        J[0, _col(f"{w}_x")], J[1, _col(f"{w}_y")], J[2, _col(f"{w}_z")] = 1.0, 1.0, 1.0
        return J

    def ball_joint(self, side: str) -> np.ndarray:
        """Plan-view motion of L: Δ_T + λ (Δ_W - Δ_T) in x and y (z unused)."""
        top = self.body(self.tops[side])
        J = top + self.lever * (self.front_wheel(side) - top)
        J[2] = 0.0
        # the tie rod holds the knuckle's steer to the body's yaw: L turns about the lever line
        w = "fl" if side == "left" else "fr"
        lever_point = self.tops[side] + self.lever * (self.w[w] - self.tops[side])
        r = self.joints[side] - lever_point
        J[0, _col("body_yaw")] -= r[1]
        J[1, _col("body_yaw")] += r[0]
        return J

    def lca(self, side: str, p: np.ndarray) -> np.ndarray:
        """Point of the massless LCA: ball joint translation plus the arm yaw about L (and body pitch/roll)."""
        r = p - self.joints[side]
        J = self.ball_joint(side)
        col = 22 if side == "left" else 23
        J[0, col], J[1, col] = -r[1], r[0]
        # out of its plan view the arm follows the body's pitch and roll about L
        J[0, _col("body_pitch")] += r[2]
        J[1, _col("body_roll")] -= r[2]
        return J


def _mirror(p: np.ndarray) -> np.ndarray:
    return p * np.array([1.0, -1.0, 1.0])


def assemble(car: ReferenceCar) -> Assembly:
    """The linear kinematics, masses, gravity and preloads of *car*.

    Parameters
    ----------
    car : ReferenceCar

    Returns
    -------
    Assembly
    """
    g = car.gravity
    L = car.wheelbase
    tyre = car.tyre
    load = np.array([car.front_static_wheel_load] * 2 + [car.rear_static_wheel_load] * 2)
    deflection = load / tyre.vertical_stiffness
    hw = tyre.unloaded_radius - deflection  # wheel-centre heights at design position
    centres = {
        "fl": np.array([0.0, car.front_track / 2, hw[0]]),
        "fr": np.array([0.0, -car.front_track / 2, hw[1]]),
        "rl": np.array([-L, car.rear_track / 2, hw[2]]),
        "rr": np.array([-L, -car.rear_track / 2, hw[3]]),
    }
    subframe_cg = np.array([-L + car.subframe_cg_ahead_of_rear_axle, 0.0, car.subframe_cg_height])
    total_cg = np.array([-car.cg_to_front_axle, 0.0, car.cg_height])
    parts = car.front_unsprung_mass * (centres["fl"] + centres["fr"]) + car.rear_unsprung_mass * (
        centres["rl"] + centres["rr"]) + car.subframe_mass * subframe_cg
    body_cg = (car.total_mass * total_cg - parts) / car.body_mass

    yf = car.front_track / 2
    tops_left = np.array([-car.strut_top_behind_axle, yf - car.strut_top_inboard, car.strut_top_height])
    joint_left = np.array([0.0, yf - car.ball_joint_inboard, car.ball_joint_height])
    lever = (car.strut_top_height - car.ball_joint_height) / (car.strut_top_height - hw[0])
    kin = _Kinematics(body_cg, subframe_cg, centres, lever,
                      {"left": tops_left, "right": _mirror(tops_left)},
                      {"left": joint_left, "right": _mirror(joint_left)})

    rows: list[np.ndarray] = []
    # -- suspension: wheel-equivalent jounce (compression +), body point above the wheel
    for side, w in (("left", "fl"), ("right", "fr")):
        above = centres[w].copy()
        above[2] = car.strut_top_height
        rows.append(kin.front_wheel(side)[2] - kin.body(above)[2])
    mr = car.rear_spring_lever_ratio
    for side, w in (("left", "rl"), ("right", "rr")):
        seat = centres[w] + np.array([(1.0 - mr) * car.rear_arm_length, 0.0, 0.0])
        # divided by the lever ratio: δ is the jounce at the wheel, f the force at the wheel
        rows.append((kin.rear_arm(side, seat)[2] - kin.body(seat)[2]) / mr)
    # -- the eight design bushings, left then right
    yr = car.rear_track / 2
    lca_f = np.array([car.lca_front_bushing_ahead, yf - car.lca_front_bushing_inboard, car.lca_bushing_height])
    lca_r = np.array([-car.lca_rear_bushing_behind, yf - car.lca_rear_bushing_inboard, car.lca_bushing_height])
    mount_f = np.array([-L + car.subframe_front_mount_ahead, car.subframe_mount_lateral, car.subframe_mount_height])
    mount_r = np.array([-L + car.subframe_rear_mount_ahead, car.subframe_mount_lateral, car.subframe_mount_height])
    pivot = np.array([-L + car.rear_arm_length, yr - car.rear_arm_pivot_inboard, car.rear_arm_pivot_height])
    axis = {"x": 0, "y": 1, "z": 2}
    for side in SIDES:
        m = (lambda p: p) if side == "left" else _mirror
        for name in BUSHINGS:
            a = axis[name[-1]]
            if name.startswith("lca_front"):
                p = m(lca_f)
                rows.append(kin.lca(side, p)[a] - kin.body(p)[a])
            elif name.startswith("lca_rear"):
                p = m(lca_r)
                rows.append(kin.lca(side, p)[a] - kin.body(p)[a])
            else:
                p = m(mount_f if name.startswith("subframe_front") else mount_r)
                rows.append(kin.subframe(p)[a] - kin.body(p)[a])
    # -- trailing-arm pivots into the subframe
    for side in SIDES:
        p = pivot if side == "left" else _mirror(pivot)
        for a in (0, 2):
            rows.append(kin.rear_arm(side, p)[a] - kin.subframe(p)[a])
    # -- tyres: wheel-centre z, x, y
    for a in (2, 0, 1):
        for side, w in (("left", "fl"), ("right", "fr")):
            rows.append(kin.front_wheel(side)[a])
        for side, w in (("left", "rl"), ("right", "rr")):
            rows.append(kin.rear_arm(side, centres[w])[a])
    # -- anti-roll bars: left minus right wheel-equivalent jounce of each axle, so that the bar reacts
    #    where the springs react (on the body above the front wheels, on the rear arms' spring seats)
    rows.append(rows[0] - rows[1])
    rows.append(rows[2] - rows[3])
    B = np.array(rows)
    assert B.shape == (len(ELEMENTS), 24)

    mass = np.array(
        [car.body_mass] * 3 + [car.body_roll_inertia, car.body_pitch_inertia, car.body_yaw_inertia]
        + [car.front_unsprung_mass] * 6
        + [car.rear_unsprung_mass, car.rear_unsprung_mass, car.rear_arm_pitch_inertia] * 2
        + [car.subframe_mass, car.subframe_mass, car.subframe_pitch_inertia, car.subframe_roll_inertia]
    )
    gravity = np.zeros(N_Q)
    for name, m_ in (("body_z", car.body_mass), ("fl_z", car.front_unsprung_mass), ("fr_z", car.front_unsprung_mass),
                     ("rl_z", car.rear_unsprung_mass), ("rr_z", car.rear_unsprung_mass),
                     ("subframe_z", car.subframe_mass)):
        gravity[_col(name)] = -m_ * g
    unsprung = np.array([car.front_unsprung_mass] * 2 + [car.rear_unsprung_mass] * 2)
    preload = load - unsprung * g

    # noise paths: body attachment forces as combinations of the element forces
    P = np.zeros((len(ELEMENTS), len(NOISE_PATHS)))
    for j, path in enumerate(NOISE_PATHS):
        side = "left" if path.endswith("left") else "right"
        k = 0 if side == "left" else 1
        if path.startswith("strut_top_z"):
            P[k, j] = 1.0
        elif path.startswith("strut_top_x"):
            # the knuckle lever's reaction at T: (λ - 1) times the ball-joint force in x
            for name in ("lca_front_bushing_x", "lca_rear_bushing_x"):
                P[ELEMENTS.index(f"{name}_{side}"), j] = lever - 1.0
        elif path.startswith("rear_spring_seat"):
            P[2 + k, j] = 1.0 / mr
        else:
            P[ELEMENTS.index(path), j] = 1.0
    seat = np.array([total_cg[0] - car.seat_behind_cg, car.seat_lateral, car.seat_height]) - body_cg
    longitudinal = np.zeros(N_Q)
    longitudinal[[_col(c) for c in ("body_x", "fl_x", "fr_x", "rl_x", "rr_x", "subframe_x")]] = 1.0
    brake = np.zeros((N_Q, 4))
    for k, side in enumerate(SIDES):
        top = tops_left if side == "left" else _mirror(tops_left)
        brake[:, k] = (kin.body(top)[0] - kin.front_wheel(side)[0])[:N_Q] / (car.strut_top_height - hw[k])
    brake[_col("rl_pitch"), 2] = 1.0
    brake[_col("rr_pitch"), 3] = 1.0
    return Assembly(B=B, mass=mass, gravity_force=gravity, preload=preload, static_wheel_load=load,
                    static_tyre_deflection=deflection, arm_yaw=B[BUSHING, 22:24].copy(), noise_paths=P,
                    seat=seat, body_cg=body_cg, subframe_cg=subframe_cg,
                    wheel_centres=np.array([centres[w] for w in WHEELS]), lever_ratio=float(lever),
                    longitudinal=longitudinal, brake_reaction=brake)
