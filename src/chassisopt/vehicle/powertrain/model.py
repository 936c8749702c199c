"""The engine-suspension models: one class per layout (seed §2.2, §4, §8; Tab. 3 and 8).

Design variables: the static linear stiffness of every mount along its local
x, y, z axes and the axial stiffness of every torque rod (N/mm): 9 for three
mounts, 7 for two mounts + rod, 10 for three mounts + rod.

Running conditions and indexes (Tab. 8):

- ``braking``, ``cornering_right``, ``cornering_left``, ``third_gear``: steady
  manoeuvres on top of gravity with the static stiffness; indexes
  ``<mount>_x``, ``<mount>_y``, ``<mount>_z`` (deflection along the mount's
  local axes, mm), ``<rod>_axial`` (axial deflection, mm) and
  ``rotation_x``, ``rotation_y``, ``rotation_z`` (powertrain rotation, deg):
  the 40-52 constraints, two-sided thresholds in the study file
  (``{ min = -10.0, max = 10.0 }``). They are signed, not magnitudes: a
  signed deflection is a smooth (rational) function of the stiffnesses that a
  surrogate follows, where its magnitude has a kink at zero; and the sign says
  which snubber is reached.
- ``uneven_road``: ``feet_transmissibility_peak``, Peak(Zp), the peak of the
  contact patch -> driver's feet vertical transmissibility over 5-20 Hz (-),
  with the ride dynamic stiffness K_din1;
- ``run_up``: ``spl_mean`` and ``spl_peak``, Mean(Spl) and Peak(Spl) of the
  2nd-order structure-borne SPL at the driver's ear, 1500-6000 rpm (50-200 Hz),
  dB re 20 µPa, with the noise dynamic stiffness K_din2.
"""

from __future__ import annotations

import hashlib
import numpy as np

from ...errors import ConfigError
from ...simulate.base import FAILED, OK, Condition, Evaluation, Index, Model
from ...space import DesignSpace, Variable
from ..parameter import parameters_or_default
from .assembly import local_stiffness, stiffness_matrix
from .modes import COORDINATES, RigidBodyModes, mode_table, rigid_body_modes
from .noise import AcousticTransfer, load_acoustic_transfer, run_up_response
from .parameters import EngineSuspensionParameters, Layout
from .statics import STEADY_MANOEUVRES, mount_deflections, static_response, steady_loads
from .transmissibility import feet_transmissibility

__all__ = ["EngineSuspension", "EngineThreeMounts", "EngineTwoMountsRod", "EngineThreeMountsRod"]

#: Bumped when the equations change, so a study store never mixes results of two versions.
EQUATIONS_VERSION = 2

#: Admissible static stiffness of a mount along a local axis and of a rod, N/mm [E, docs/physics.md §4.7 ranges widened].
MOUNT_STIFFNESS_RANGE = (30.0, 600.0)
ROD_STIFFNESS_RANGE = (50.0, 500.0)

_MANOEUVRE_TEXT = {
    "braking": "progressive braking, steady {braking:g} g deceleration, plus gravity",
    "cornering_right": "right cornering, steady {cornering:g} g, plus gravity",
    "cornering_left": "left cornering, steady {cornering:g} g, plus gravity",
    "third_gear": "3rd-gear full throttle: {torque:.0f} N*m at the drive shafts, {accel:g} m/s^2, plus gravity",
}
#: Designs per transmissibility chunk: 128 x 601 frequencies of 6x6 complex systems is about 45 MB.
_TRANSMISSIBILITY_CHUNK = 128


class EngineSuspension(Model):
    """Powertrain on its mounts: steady manoeuvres, uneven road, run-up noise.

    Parameters
    ----------
    parameters : EngineSuspensionParameters, optional
        Fixed data; the layout defaults to the class's reference layout
        (``data/engine_layouts.toml``), the powertrain to the I4 + transaxle of
        docs/physics.md §4.7.

    Notes
    -----
    Static cases use the static stiffness, the uneven road ``κ_d1 K (1 + jη)``,
    the run-up ``κ_d2 K (1 + jη)`` (docs/physics.md §4.9). A design whose stiffness
    matrix is not positive definite (mounts leaving a rigid-body motion free) is
    a failed row with that message.
    """

    name = "engine_suspension"
    reference_layout_name = "two_mounts_rod"
    preferred_batch_size = 512

    def __init__(self, parameters: EngineSuspensionParameters | None = None) -> None:
        parameters = parameters_or_default(type(self).__name__, parameters, EngineSuspensionParameters)
        self.parameter_set = parameters.resolved(self.reference_layout_name)
        self.layout: Layout = self.parameter_set.layout  # type: ignore[assignment]
        self.powertrain = self.parameter_set.powertrain
        try:
            self.transfer: AcousticTransfer = load_acoustic_transfer(self.parameter_set.acoustic_transfer_file
                                                                     or None)
        except ConfigError as exc:
            raise ConfigError(f"model.parameters.acoustic_transfer_file: {exc}") from None
        self.space = DesignSpace(self._variables())
        self.conditions = self._conditions()
        # fail now, not in a worker, when the TFA table misses a mount or the band
        self.transfer.at(self._run_up_rpm() / 30.0, self.layout)

    # -- set-up -------------------------------------------------------------------
    def _variables(self) -> tuple[Variable, ...]:
        out = []
        for m in self.layout.mounts:
            for axis in m.design_axes:
                ref = m.stiffness["xyz".index(axis)]
                lo, hi = ROD_STIFFNESS_RANGE if m.kind == "rod" else MOUNT_STIFFNESS_RANGE
                lo, hi = min(lo, ref), max(hi, ref)
                text = (f"{m.name} axial static stiffness (along the rod)" if m.kind == "rod" else
                        f"{m.name} static stiffness along its local {axis}")
                out.append(Variable(m.variable_name(axis), lo, hi, ref, "N/mm", text, 1000.0))
        return tuple(out)

    def _displacement_indexes(self) -> tuple[Index, ...]:
        out = []
        for m in self.layout.mounts:
            if m.kind == "rod":
                out.append(Index(f"{m.name}_axial", "mm", "min", f"axial deflection of {m.name} (signed)"))
            else:
                out += [Index(f"{m.name}_{a}", "mm", "min", f"deflection of {m.name} along its local {a} (signed)")
                        for a in "xyz"]
        out += [Index(f"rotation_{a}", "deg", "min", f"powertrain rotation about {a} (signed)") for a in "xyz"]
        return tuple(out)

    def _conditions(self) -> tuple[Condition, ...]:
        p = self.parameter_set
        disp = self._displacement_indexes()
        conds = []
        for name in STEADY_MANOEUVRES:
            text = _MANOEUVRE_TEXT[name].format(braking=p.braking_deceleration, cornering=p.cornering_acceleration,
                                                torque=self.powertrain.third_gear_axle_torque,
                                                accel=p.third_gear_acceleration)
            conds.append(Condition(name, disp, text, {"kind": "steady"}))
        conds.append(Condition(
            "uneven_road",
            (Index("feet_transmissibility_peak", "-", "min",
                   f"Peak(Zp): peak |z_feet / z_road| over {p.transmissibility_band_min:g}-"
                   f"{p.transmissibility_band_max:g} Hz"),),
            "linearised vehicle, front contact-patch input, driver's feet output", {"kind": "frf"}))
        conds.append(Condition(
            "run_up",
            (Index("spl_mean", "dB", "min", "Mean(Spl): mean 2nd-order SPL at the driver's ear over the run-up"),
             Index("spl_peak", "dB", "min", "Peak(Spl): peak 2nd-order SPL at the driver's ear over the run-up")),
            f"full-load run-up {p.run_up_speed_min:g}-{p.run_up_speed_max:g} rpm, 2nd order "
            f"{p.run_up_speed_min / 30:g}-{p.run_up_speed_max / 30:g} Hz", {"kind": "noise"}))
        return tuple(conds)

    def _run_up_rpm(self) -> np.ndarray:
        p = self.parameter_set
        return np.linspace(p.run_up_speed_min, p.run_up_speed_max, p.run_up_points)

    def _band(self) -> np.ndarray:
        p = self.parameter_set
        return np.linspace(p.transmissibility_band_min, p.transmissibility_band_max, p.transmissibility_points)

    def parameters(self) -> dict:
        tfa = hashlib.sha256(repr(sorted((k, v.tolist()) for k, v in self.transfer.values.items())).encode()
                             + self.transfer.frequency.tobytes()).hexdigest()[:16]
        return {"equations": EQUATIONS_VERSION, **self.parameter_set.to_dict(), "acoustic_transfer": tfa}

    # -- physics, batched over designs ---------------------------------------------
    def local_stiffness(self, X: np.ndarray) -> np.ndarray:
        """Static local stiffness of every mount, (n_designs, n_mounts, 3) N/m, for designs in N/mm."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        return local_stiffness(self.layout, X * self.space.scale)

    def stiffness_matrix(self, X: np.ndarray) -> np.ndarray:
        """Static 6x6 stiffness at the CG, (n_designs, 6, 6)."""
        return stiffness_matrix(self.layout, self.local_stiffness(X))

    def static_cases(self, X: np.ndarray) -> dict[str, np.ndarray]:
        """CG displacement ``q`` (n_designs, 6; m, rad) of gravity and every steady manoeuvre."""
        K = self.stiffness_matrix(X)
        return {name: static_response(K, load) for name, load in steady_loads(self.parameter_set).items()}

    def modes(self, X: np.ndarray) -> RigidBodyModes:
        """Rigid-body modes on the static stiffness, KED and TRA share."""
        pt = self.powertrain
        return rigid_body_modes(self.stiffness_matrix(X), pt.mass_matrix, pt.inertia_matrix,
                                np.asarray(pt.crank_axis))

    def mode_table(self, x: np.ndarray | None = None):
        """Modes, kinetic-energy decoupling and TRA share of one design (default: the reference), a DataFrame."""
        return mode_table(self.modes(self._one(x)))

    def statics_table(self, x: np.ndarray | None = None):
        """Gravity and the steady manoeuvres for one design: CG motion (mm, deg) and mount deflections (mm)."""
        import pandas as pd

        rows = {}
        for name, q in self.static_cases(self._one(x)).items():
            row = {f"u_{a}_mm": 1e3 * q[0, i] for i, a in enumerate("xyz")}
            row.update({f"rotation_{a}_deg": float(np.rad2deg(q[0, 3 + i])) for i, a in enumerate("xyz")})
            d = mount_deflections(self.layout, q)[0] * 1e3
            for i, m in enumerate(self.layout.mounts):
                if m.kind == "rod":
                    row[f"{m.name}_axial_mm"] = d[i, 0]
                else:
                    row.update({f"{m.name}_{a}_mm": d[i, j] for j, a in enumerate("xyz")})
            rows[name] = row
        return pd.DataFrame(rows).T

    def describe(self, x: np.ndarray | None = None) -> str:
        """Layout, modes with their decoupling, torque-roll axis and steady cases of one design, as text."""
        x1 = self._one(x)
        pt = self.powertrain
        lines = [f"{self.name}: {self.layout.description or self.layout.name} [{self.layout.source}]",
                 f"powertrain {pt.mass:g} kg, inertia at the CG (kg*m^2) {[list(r) for r in pt.inertia]}; "
                 f"crank axis {list(pt.crank_axis)}", "",
                 f"{'mount':<18s}{'kind':<6s}{'position (m)':<26s}{'orientation (deg)':<22s}stiffness x/y/z (N/mm)"]
        k = self.local_stiffness(x1)[0] / 1e3
        for i, m in enumerate(self.layout.mounts):
            lines.append(f"{m.name:<18s}{m.kind:<6s}{str(list(m.position)):<26s}{str(list(m.orientation)):<22s}"
                         f"{' / '.join(f'{v:g}' for v in k[i])}")
        modes = self.modes(x1)
        tra = modes.tra
        angle = np.rad2deg(np.arccos(np.clip(abs(tra @ np.asarray(pt.crank_axis)), 0, 1)))
        lines += ["", f"torque-roll axis (vehicle axes): ({tra[0]:.3f}, {tra[1]:.3f}, {tra[2]:.3f}), "
                      f"{angle:.1f} deg from the crank axis", "",
                  "rigid-body modes (kinetic-energy distribution, % per coordinate; TRA: rotation about the TRA)"]
        table = mode_table(modes)
        lines.append(f"{'mode':<5s}{'Hz':>7s}  {'dominant':<9s}" + "".join(f"{c:>6s}" for c in COORDINATES)
                     + f"{'TRA':>6s}")
        for k_, row in table.iterrows():
            lines.append(f"{k_:<5d}{row.frequency_hz:7.2f}  {row.dominant:<9s}"
                         + "".join(f"{row[f'ked_{c}_pct']:6.0f}" for c in COORDINATES) + f"{row.tra_roll_pct:6.0f}")
        lines += ["", "steady cases (CG displacement mm, rotation deg, mount deflections mm in local axes)"]
        lines.append(self.statics_table(x1).round(2).to_string())
        ev = self.evaluate_all(x1)
        idx = [n for n in self.index_names if not n.startswith(STEADY_MANOEUVRES)]
        lines += ["", "indexes: " + ", ".join(f"{n} = {ev.Y[0, self.index_names.index(n)]:.4g}" for n in idx)]
        return "\n".join(lines)

    def study_defaults(self) -> dict:
        """What ``chassisopt init`` writes: the three objectives, a threshold per displacement, no reduction.

        Returns
        -------
        dict
            ``objectives`` (index names), ``constraints`` (index name -> (limit, unit): the
            signed index must stay within ±limit),
            ``reduce_threshold`` (1.0: the seed runs no correlation analysis here, §8),
            ``fit`` (surrogate kinds, folds and kriging options).
        """
        p = self.parameter_set
        constraints = {}
        for cond in self.conditions:
            if cond.name not in STEADY_MANOEUVRES:
                continue
            for full, idx in zip(cond.index_names, cond.indexes):
                limit = (p.rotation_limit if idx.unit == "deg" else
                         p.rod_displacement_limit if idx.name.endswith("_axial") else p.mount_displacement_limit)
                constraints[full] = (limit, idx.unit)
        # 43-55 outputs on 1024 runs: one shared set of kriging length scales from a single start fits
        # them all to 0.2 % mean error (the validation set measures it); per-output fits and
        # cross-validation would multiply the fit time by the outputs and the folds
        fit = {"kinds": ["quadratic", "kriging"], "folds": 0,
               "kriging": {"hyperparameters": "shared", "n_restarts": 0}}
        return {"objectives": ["run_up.spl_mean", "run_up.spl_peak", "uneven_road.feet_transmissibility_peak"],
                "constraints": constraints, "reduce_threshold": 1.0, "fit": fit}

    def _one(self, x: np.ndarray | None) -> np.ndarray:
        if x is None:
            return self.space.reference
        return self.space.validate(np.atleast_2d(np.asarray(x, dtype=float)))[:1]

    # -- evaluation ----------------------------------------------------------------
    def _evaluate(self, X: np.ndarray, condition: Condition) -> Evaluation:
        n = X.shape[0]
        k_local = self.local_stiffness(X)
        K = stiffness_matrix(self.layout, k_local)
        eig = np.linalg.eigvalsh(K)
        lowest = eig[:, 0]
        # relative to the stiffest direction: a free motion shows up as round-off, not as an exact zero
        ok = np.isfinite(eig).all(axis=1) & (lowest > 1e-9 * np.abs(eig[:, -1]))
        Y = np.full((n, len(condition.indexes)), np.nan)
        rows = np.flatnonzero(ok)
        if rows.size:
            Y[rows] = self._compute(condition.name, K[rows], k_local[rows])
        status = np.where(ok, OK, FAILED).astype(object)
        message = ["" if good else f"{self.name}: stiffness matrix not positive definite (lowest eigenvalue "
                   f"{low:.3g}): the mounts leave a rigid-body motion of the powertrain free"
                   for good, low in zip(ok, lowest)]
        return Evaluation(Y, status, message)

    def _compute(self, condition: str, K: np.ndarray, k_local: np.ndarray) -> np.ndarray:
        p = self.parameter_set
        if condition in STEADY_MANOEUVRES:
            q = static_response(K, steady_loads(p)[condition])
            d = mount_deflections(self.layout, q) * 1e3
            cols = []
            for i, m in enumerate(self.layout.mounts):
                cols += [d[:, i, 0]] if m.kind == "rod" else [d[:, i, 0], d[:, i, 1], d[:, i, 2]]
            cols += [np.rad2deg(q[:, 3 + j]) for j in range(3)]
            return np.column_stack(cols)
        if condition == "uneven_road":
            pt = self.powertrain
            freq = self._band()
            peaks = np.empty(K.shape[0])
            for start in range(0, K.shape[0], _TRANSMISSIBILITY_CHUNK):
                part = slice(start, start + _TRANSMISSIBILITY_CHUNK)
                block = K[part][:, [2, 4]][:, :, [2, 4]] * p.dynamic_factor_ride * (1 + 1j * p.loss_factor)
                T = feet_transmissibility(p.vehicle, pt.mass, pt.inertia_matrix[1, 1], block, freq)
                peaks[part] = T.max(axis=1)
            return peaks[:, None]
        res = run_up_response(self.layout, self.powertrain, k_local, self._run_up_rpm(), self.transfer,
                              dynamic_factor=p.dynamic_factor_noise, loss_factor=p.loss_factor)
        return np.column_stack([res.spl.mean(axis=1), res.spl.max(axis=1)])


class EngineThreeMounts(EngineSuspension):
    """Three mounts (engine side, transaxle side, rear lower): 9 design variables, 48 displacement indexes."""

    name = "engine_three_mounts"
    reference_layout_name = "three_mounts"


class EngineTwoMountsRod(EngineSuspension):
    """Two mounts + lower torque rod (barycentric): 7 design variables, 40 displacement indexes."""

    name = "engine_two_mounts_rod"
    reference_layout_name = "two_mounts_rod"


class EngineThreeMountsRod(EngineSuspension):
    """Three mounts + torque rod: 10 design variables, 52 displacement indexes."""

    name = "engine_three_mounts_rod"
    reference_layout_name = "three_mounts_rod"

