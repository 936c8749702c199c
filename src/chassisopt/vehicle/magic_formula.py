"""Magic Formula tyre: lateral and longitudinal force, combined slip, relaxation (docs/physics.md §3.1-3.2).

The formulas are those of MF 5.2 (Pacejka, *Tyre and Vehicle Dynamics*, 2006,
§4.3.2), which MF 6.1 reduces to at nominal inflation pressure: ``PKY4`` (2 when
absent) replaces the fixed "2" of the cornering-stiffness law, so MF 6.1 files
read as well, without their pressure terms. ISO sign convention: a positive
slip angle gives a negative lateral force with the shipped coefficients.

Pure slip, with ``dfz = (F_z - F_z0')/F_z0'`` and ``F_z0' = F_z0 λ_Fz0``::

    S_Hy = (pHy1 + pHy2 dfz) λ_Hy + pHy3 γ
    S_Vy = F_z ((pVy1 + pVy2 dfz) λ_Vy + (pVy3 + pVy4 dfz) γ) λ_μy
    μ_y  = (pDy1 + pDy2 dfz)(1 - pDy3 γ²) λ_μy,          D_y = μ_y F_z
    E_y  = (pEy1 + pEy2 dfz)(1 - (pEy3 + pEy4 γ) sgn α_y) λ_Ey  <= 1
    K_yα = pKy1 F_z0' sin(pKy4 atan(F_z/(pKy2 F_z0'))) (1 - pKy3 |γ|) λ_Ky
    F_y0 = D_y sin(C_y atan(B_y α_y - E_y (B_y α_y - atan(B_y α_y)))) + S_Vy

and the same structure for ``F_x0`` with ``K_xκ = F_z (pKx1 + pKx2 dfz) exp(pKx3 dfz) λ_Kx``.
Combined slip multiplies the pure-slip forces by the cosine weighting
functions ``G_xα`` and ``G_yκ`` and adds the κ-induced side force ``S_Vyκ``.
Relaxation: ``σ_α = pTy1 sin(2 atan(F_z/(pTy2 F_z0'))) R_0 λ_Fz0 λ_σα`` and
``σ_α dα'/dt + V α' = V α`` (:func:`relaxed_slip_rate`).

Every force function is vectorised: its array arguments broadcast against each
other (one call evaluates the four wheels of a batch of designs). Units SI:
rad, N, m. A vertical load of 0 or less (a wheel in the air) gives 0 N.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ConfigError
from .tir import TirFile, read_tir

__all__ = ["MagicFormulaTyre", "relaxed_slip_rate", "SCALING_FACTORS", "SHIPPED_TYRE"]

FloatArray = NDArray[np.float64]

#: The shipped parameter set: Pacejka (2006), Table A3.1, 205/60R15 91V at 2.2 bar.
SHIPPED_TYRE = "pacejka2006_205_60r15.tir"

#: Scaling factors (1 when absent from a file): the calibration knobs of a tyre.
SCALING_FACTORS = ("LFZO", "LCX", "LMUX", "LEX", "LKX", "LHX", "LVX", "LCY", "LMUY", "LEY", "LKY",
                   "LHY", "LVY", "LXAL", "LYKA", "LVYKA", "LSGAL")
#: Coefficients that shift the curve at zero camber (conicity and ply steer).
LATERAL_SHIFTS = ("PHY1", "PHY2", "PVY1", "PVY2")


_KERNEL_KEYS = tuple(
    f"{p}{n}" for p, top in (("PCY", 1), ("PDY", 3), ("PEY", 4), ("PKY", 4), ("PHY", 3), ("PVY", 4), ("PCX", 1),
                             ("PDX", 3), ("PEX", 4), ("PKX", 3), ("PHX", 2), ("PVX", 2), ("RBX", 2), ("RCX", 1),
                             ("REX", 2), ("RHX", 1), ("RBY", 3), ("RCY", 1), ("REY", 2), ("RHY", 2), ("RVY", 6),
                             ("PTY", 2))
    for n in range(1, top + 1))


def _first_bad(arr: FloatArray, ok: NDArray[np.bool_]) -> float:
    return float(np.broadcast_to(arr, ok.shape)[~ok].ravel()[0])


@dataclass(frozen=True)
class MagicFormulaTyre:
    """A Magic Formula tyre: its coefficients, by their ``.tir`` names.

    Parameters
    ----------
    coefficients : dict of str to float
        ``.tir`` keys (upper case) to values, SI. A missing coefficient is 0, a
        missing scaling factor 1, a missing ``PKY4`` 2 (the MF convention).
        ``FNOMIN`` (N) and ``UNLOADED_RADIUS`` (m) are required.
    source : str
        Where the coefficients come from (a file path, a citation).

    Examples
    --------
    >>> tyre = MagicFormulaTyre.shipped()
    >>> round(float(tyre.lateral_force(np.radians(2.0), 4000.0)), 1)   # docs/physics.md §3.2
    -1504.9
    """

    coefficients: dict[str, float] = field(default_factory=dict)
    source: str = ""

    def __post_init__(self) -> None:
        where = f"MagicFormulaTyre({self.source or 'coefficients'})"
        coeffs = {str(k).upper(): v for k, v in dict(self.coefficients).items()}
        for key, value in coeffs.items():
            if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
                    or not np.isfinite(value):
                raise ConfigError(f"{where}: {key} must be a finite number, got {value!r}")
            coeffs[key] = float(value)
        for key in ("FNOMIN", "UNLOADED_RADIUS"):
            if coeffs.get(key, 0.0) <= 0:
                raise ConfigError(f"{where}: {key} must be > 0, got {coeffs.get(key)!r}")
        for key in SCALING_FACTORS:
            if coeffs.get(key, 1.0) < 0:
                raise ConfigError(f"{where}: scaling factor {key} must be >= 0, got {coeffs[key]!r}")
        if coeffs.get("LFZO", 1.0) == 0:
            raise ConfigError(f"{where}: scaling factor LFZO must be > 0, got 0.0")
        object.__setattr__(self, "coefficients", coeffs)
        # every coefficient the kernels read, defaults filled in: one dict lookup each, no method call
        full = {key: 0.0 for key in _KERNEL_KEYS}
        full.update({key: 1.0 for key in SCALING_FACTORS})
        full["PKY4"] = 2.0
        full.update(coeffs)
        object.__setattr__(self, "_c", full)

    # -- construction ------------------------------------------------------------
    @classmethod
    def from_tir(cls, path: str | Path) -> "MagicFormulaTyre":
        """Read a ``.tir`` tyre property file (see :mod:`chassisopt.vehicle.tir`)."""
        tir: TirFile = read_tir(path)
        return cls(dict(tir.values), source=str(path))

    @classmethod
    def shipped(cls) -> "MagicFormulaTyre":
        """The shipped Pacejka (2006) 205/60R15 set (:data:`SHIPPED_TYRE`)."""
        with resources.as_file(resources.files("chassisopt.data") / SHIPPED_TYRE) as path:
            tyre = cls.from_tir(path)
        return replace(tyre, source=f"chassisopt/data/{SHIPPED_TYRE}")

    def scaled(self, **factors: float) -> "MagicFormulaTyre":
        """A copy with scaling factors set, e.g. ``scaled(LKY=1.3)``.

        Raises
        ------
        chassisopt.errors.ConfigError
            For a name that is not one of :data:`SCALING_FACTORS`.
        """
        for name in factors:
            if name.upper() not in SCALING_FACTORS:
                raise ConfigError(f"MagicFormulaTyre.scaled: {name!r} is not a scaling factor; "
                                  f"they are {', '.join(SCALING_FACTORS)}")
        return replace(self, coefficients={**self.coefficients, **{k.upper(): v for k, v in factors.items()}})

    def without_lateral_shifts(self) -> "MagicFormulaTyre":
        """A copy with conicity and ply steer (``PHY1, PHY2, PVY1, PVY2``) set to 0.

        A vehicle model with the same tyre on both sides either mirrors these
        shifts or drops them (docs/physics.md §3.2); dropping them makes ``F_y`` odd in α.
        """
        return replace(self, coefficients={**self.coefficients, **{k: 0.0 for k in LATERAL_SHIFTS}})

    # -- data --------------------------------------------------------------------
    def __getitem__(self, key: str) -> float:
        """A coefficient by its ``.tir`` name; its MF default when absent."""
        value = self._c.get(key)  # type: ignore[attr-defined]
        return value if value is not None else (1.0 if key in SCALING_FACTORS else 0.0)

    @property
    def nominal_load(self) -> float:
        """``F_z0' = FNOMIN · LFZO``, N."""
        return self["FNOMIN"] * self["LFZO"]

    @property
    def unloaded_radius(self) -> float:
        """``R_0``, m."""
        return self["UNLOADED_RADIUS"]

    def to_dict(self) -> dict:
        return {"source": self.source, "coefficients": dict(sorted(self.coefficients.items()))}

    # -- checked public functions ------------------------------------------------------
    def _check(self, where: str, **arrays: ArrayLike) -> list[FloatArray]:
        out = []
        for name, value in arrays.items():
            arr = np.asarray(value, dtype=float)
            ok = np.isfinite(arr)
            if not ok.all():
                raise ConfigError(f"MagicFormulaTyre.{where}: {name} must be finite, got {_first_bad(arr, ok)!r}")
            out.append(arr)
        return out

    def lateral_force(self, slip_angle: ArrayLike, vertical_load: ArrayLike, camber: ArrayLike = 0.0) -> FloatArray:
        """Pure-slip lateral force ``F_y0`` (ISO sign).

        Parameters
        ----------
        slip_angle : array_like, rad
            ISO slip angle α.
        vertical_load : array_like, N
            ``F_z`` (0 or less gives 0 N).
        camber : array_like, rad, optional
            Inclination angle γ.

        Returns
        -------
        ndarray of the broadcast shape, N
        """
        a, fz, g = self._check("lateral_force", slip_angle=slip_angle, vertical_load=vertical_load, camber=camber)
        return self._lateral(a, fz, g)[0]

    def longitudinal_force(self, slip_ratio: ArrayLike, vertical_load: ArrayLike,
                           camber: ArrayLike = 0.0) -> FloatArray:
        """Pure-slip longitudinal force ``F_x0``.

        Parameters
        ----------
        slip_ratio : array_like, -
            κ (positive when driving).
        vertical_load : array_like, N
        camber : array_like, rad, optional

        Returns
        -------
        ndarray of the broadcast shape, N
        """
        k, fz, g = self._check("longitudinal_force", slip_ratio=slip_ratio, vertical_load=vertical_load, camber=camber)
        return self._longitudinal(k, fz, g)

    def combined_forces(self, slip_ratio: ArrayLike, slip_angle: ArrayLike, vertical_load: ArrayLike,
                        camber: ArrayLike = 0.0) -> tuple[FloatArray, FloatArray]:
        """Longitudinal and lateral force under combined slip (MF 5.2 cosine weighting).

        Parameters
        ----------
        slip_ratio : array_like, -
        slip_angle : array_like, rad
        vertical_load : array_like, N
        camber : array_like, rad, optional

        Returns
        -------
        (F_x, F_y) : ndarrays of the broadcast shape, N
            At ``κ = 0`` ``F_y`` is ``F_y0``; at ``α = 0`` ``F_x`` is ``F_x0``.
        """
        k, a, fz, g = self._check("combined_forces", slip_ratio=slip_ratio, slip_angle=slip_angle,
                                  vertical_load=vertical_load, camber=camber)
        return self._combined(k, a, fz, g)

    def cornering_stiffness(self, vertical_load: ArrayLike, camber: ArrayLike = 0.0) -> FloatArray:
        """``K_yα = dF_y0/dα`` at ``α_y = 0`` (N/rad; negative in ISO sign with this set)."""
        fz, g = self._check("cornering_stiffness", vertical_load=vertical_load, camber=camber)
        return self._cornering_stiffness(np.maximum(fz, 0.0), g)

    def longitudinal_slip_stiffness(self, vertical_load: ArrayLike) -> FloatArray:
        """``K_xκ = dF_x0/dκ`` at ``κ_x = 0``, N."""
        (fz,) = self._check("longitudinal_slip_stiffness", vertical_load=vertical_load)
        return self._longitudinal_slip_stiffness(np.maximum(fz, 0.0))

    def longitudinal_friction(self, vertical_load: ArrayLike, camber: ArrayLike = 0.0) -> FloatArray:
        """Peak longitudinal friction coefficient ``μ_x = (pDx1 + pDx2 dfz)(1 - pDx3 γ²) λ_μx``, -.

        ``D_x = μ_x F_z`` is the largest longitudinal force at that load (the friction limit).
        """
        fz, g = self._check("longitudinal_friction", vertical_load=vertical_load, camber=camber)
        return self._longitudinal_friction(np.maximum(fz, 0.0), g)

    def relaxation_length(self, vertical_load: ArrayLike, camber: ArrayLike = 0.0) -> FloatArray:
        """Lateral relaxation length ``σ_α`` (MF 5.2), m."""
        fz, g = self._check("relaxation_length", vertical_load=vertical_load, camber=camber)
        return self._relaxation_length(np.maximum(fz, 0.0), g)

    # -- unchecked forms for a model's right-hand side ---------------------------------
    # A model checks its states once per design at set-up and must never raise on a diverging
    # row (NaN in, NaN out), so its right-hand side calls these instead of the checking methods.
    def lateral_force_unchecked(self, alpha: FloatArray, fz: FloatArray, g: FloatArray | float = 0.0) -> FloatArray:
        """:meth:`lateral_force` without the argument checks (ISO sign; N for ``α`` in rad, ``F_z`` in N)."""
        return self._lateral(alpha, fz, g)[0]

    def cornering_stiffness_unchecked(self, fz: FloatArray, g: FloatArray | float = 0.0) -> FloatArray:
        """:meth:`cornering_stiffness` without the checks, for ``F_z >= 0`` (N), N/rad."""
        return self._cornering_stiffness(fz, g)

    def relaxation_length_unchecked(self, fz: FloatArray, g: FloatArray | float = 0.0) -> FloatArray:
        """:meth:`relaxation_length` without the checks, for ``F_z >= 0`` (N), m."""
        return self._relaxation_length(fz, g)

    def longitudinal_slip_stiffness_unchecked(self, fz: FloatArray) -> FloatArray:
        """:meth:`longitudinal_slip_stiffness` without the checks, for ``F_z >= 0`` (N), N."""
        return self._longitudinal_slip_stiffness(fz)

    def longitudinal_friction_unchecked(self, fz: FloatArray, g: FloatArray | float = 0.0) -> FloatArray:
        """:meth:`longitudinal_friction` without the checks, for ``F_z >= 0`` (N), -."""
        return self._longitudinal_friction(fz, g)

    # -- kernels (unchecked) --------------------------------------------------------
    def _relaxation_length(self, fz: FloatArray, g: FloatArray | float = 0.0) -> FloatArray:
        c = self._c  # type: ignore[attr-defined]
        fz0 = self.nominal_load
        pty2 = c["PTY2"]
        if pty2 <= 0:
            raise ConfigError(f"MagicFormulaTyre({self.source}): PTY2 must be > 0 for a relaxation length, "
                              f"got {pty2!r}")
        return (c["PTY1"] * np.sin(2.0 * np.arctan(fz / (pty2 * fz0))) * (1.0 - c["PKY3"] * np.abs(g))
                * self.unloaded_radius * c["LFZO"] * c["LSGAL"])

    def _longitudinal_slip_stiffness(self, fz: FloatArray) -> FloatArray:
        c = self._c  # type: ignore[attr-defined]
        dfz = fz / self.nominal_load - 1.0
        return fz * (c["PKX1"] + c["PKX2"] * dfz) * np.exp(c["PKX3"] * dfz) * c["LKX"]

    def _longitudinal_friction(self, fz: FloatArray, g: FloatArray | float = 0.0) -> FloatArray:
        c = self._c  # type: ignore[attr-defined]
        dfz = fz / self.nominal_load - 1.0
        return (c["PDX1"] + c["PDX2"] * dfz) * (1.0 - c["PDX3"] * g * g) * c["LMUX"]

    def _cornering_stiffness(self, fz: FloatArray, g: FloatArray | float) -> FloatArray:
        c = self._c  # type: ignore[attr-defined]
        fz0 = self.nominal_load
        return (c["PKY1"] * fz0 * np.sin(c["PKY4"] * np.arctan(fz / (c["PKY2"] * fz0)))
                * (1.0 - c["PKY3"] * np.abs(g)) * c["LKY"])

    def _lateral(self, alpha: FloatArray, fz: FloatArray, g: FloatArray | float = 0.0
                 ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``F_y0``, ``μ_y`` and ``dfz`` (the last two for combined slip)."""
        c = self._c  # type: ignore[attr-defined]
        fz0 = self.nominal_load
        loaded = fz > 0
        fz = np.where(loaded, fz, 1e-6 * fz0)  # a wheel in the air: computed at a tiny load, then zeroed
        dfz = fz / fz0 - 1.0
        s_hy = (c["PHY1"] + c["PHY2"] * dfz) * c["LHY"] + c["PHY3"] * g
        s_vy = fz * ((c["PVY1"] + c["PVY2"] * dfz) * c["LVY"]
                     + (c["PVY3"] + c["PVY4"] * dfz) * g) * c["LMUY"]
        alpha_y = alpha + s_hy
        c_y = c["PCY1"] * c["LCY"]
        mu_y = (c["PDY1"] + c["PDY2"] * dfz) * (1.0 - c["PDY3"] * g * g) * c["LMUY"]
        d_y = mu_y * fz
        e_y = np.minimum((c["PEY1"] + c["PEY2"] * dfz)
                         * (1.0 - (c["PEY3"] + c["PEY4"] * g) * np.sign(alpha_y)) * c["LEY"], 1.0)
        b_y = self._cornering_stiffness(fz, g) / (c_y * d_y)
        ba = b_y * alpha_y
        fy = d_y * np.sin(c_y * np.arctan(ba - e_y * (ba - np.arctan(ba)))) + s_vy
        return np.where(loaded, fy, 0.0), mu_y, dfz

    def _longitudinal(self, kappa: FloatArray, fz: FloatArray, g: FloatArray | float = 0.0) -> FloatArray:
        c = self._c  # type: ignore[attr-defined]
        fz0 = self.nominal_load
        loaded = fz > 0
        fz = np.where(loaded, fz, 1e-6 * fz0)
        dfz = fz / fz0 - 1.0
        s_hx = (c["PHX1"] + c["PHX2"] * dfz) * c["LHX"]
        s_vx = fz * (c["PVX1"] + c["PVX2"] * dfz) * c["LVX"] * c["LMUX"]
        kappa_x = kappa + s_hx
        c_x = c["PCX1"] * c["LCX"]
        d_x = self._longitudinal_friction(fz, g) * fz
        e_x = np.minimum((c["PEX1"] + c["PEX2"] * dfz + c["PEX3"] * dfz * dfz)
                         * (1.0 - c["PEX4"] * np.sign(kappa_x)) * c["LEX"], 1.0)
        b_x = self._longitudinal_slip_stiffness(fz) / (c_x * d_x)
        bk = b_x * kappa_x
        fx = d_x * np.sin(c_x * np.arctan(bk - e_x * (bk - np.arctan(bk)))) + s_vx
        return np.where(loaded, fx, 0.0)

    @staticmethod
    def _weight(b: FloatArray, c: float, e: FloatArray | float, s: FloatArray) -> FloatArray:
        bs = b * s
        return np.cos(c * np.arctan(bs - e * (bs - np.arctan(bs))))

    def _combined(self, kappa: FloatArray, alpha: FloatArray, fz: FloatArray, g: FloatArray | float
                  ) -> tuple[FloatArray, FloatArray]:
        c = self._c  # type: ignore[attr-defined]
        fx0 = self._longitudinal(kappa, fz, g)
        fy0, mu_y, dfz = self._lateral(alpha, fz, g)
        # G_xα: reduction of F_x by the slip angle
        b_xa = c["RBX1"] * np.cos(np.arctan(c["RBX2"] * kappa)) * c["LXAL"]
        c_xa = c["RCX1"]
        e_xa = np.minimum(c["REX1"] + c["REX2"] * dfz, 1.0)
        s_hxa = c["RHX1"]
        g_xa = (self._weight(b_xa, c_xa, e_xa, alpha + s_hxa)
                / self._weight(b_xa, c_xa, e_xa, np.full_like(b_xa, s_hxa)))
        # G_yκ and the κ-induced side force S_Vyκ
        b_yk = c["RBY1"] * np.cos(np.arctan(c["RBY2"] * (alpha - c["RBY3"]))) * c["LYKA"]
        c_yk = c["RCY1"]
        e_yk = np.minimum(c["REY1"] + c["REY2"] * dfz, 1.0)
        s_hyk = c["RHY1"] + c["RHY2"] * dfz
        g_yk = self._weight(b_yk, c_yk, e_yk, kappa + s_hyk) / self._weight(b_yk, c_yk, e_yk, s_hyk + 0.0 * b_yk)
        loaded = fz > 0
        d_vyk = (mu_y * np.where(loaded, fz, 0.0) * (c["RVY1"] + c["RVY2"] * dfz + c["RVY3"] * g)
                 * np.cos(np.arctan(c["RVY4"] * alpha)))
        s_vyk = d_vyk * np.sin(c["RVY5"] * np.arctan(c["RVY6"] * kappa)) * c["LVYKA"]
        return g_xa * fx0, g_yk * fy0 + s_vyk


def relaxed_slip_rate(relaxed: ArrayLike, slip: ArrayLike, speed: ArrayLike, relaxation_length: ArrayLike
                      ) -> FloatArray:
    """Rate of the relaxed slip of a first-order tyre: ``dα'/dt = (V/σ)(α - α')``.

    Parameters
    ----------
    relaxed : array_like
        Relaxed slip α' (the state), rad (or - for κ').
    slip : array_like
        Kinematic slip α, same unit.
    speed : array_like, m/s
        Forward speed of the wheel centre V (>= 0).
    relaxation_length : array_like, m
        σ (> 0).

    Returns
    -------
    ndarray of the broadcast shape, unit of slip per s
    """
    sigma = np.asarray(relaxation_length, dtype=float)
    if not np.all(sigma > 0):
        raise ConfigError(f"relaxed_slip_rate: relaxation_length must be > 0 m, got {_first_bad(sigma, sigma > 0)!r}")
    return np.asarray(speed, dtype=float) / sigma * (np.asarray(slip, dtype=float) - np.asarray(relaxed, dtype=float))
