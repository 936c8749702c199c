"""Problems with known answers, shipped as models (like SALib's Ishigami).

Each problem is a :class:`~chassisopt.simulate.Model` a study can run, and
knows its exact Pareto front (``exact_front``), so that every stage of the
method (DOE, surrogate, search, robustness) can be checked against the truth.

Problems
--------
LinearQuarterCar
    The linear 2-DOF quarter car on an ISO 8608 road modelled as white road
    velocity: RMS body acceleration, dynamic tyre force and suspension travel
    in closed form (checked against the Lyapunov equation and a time-domain
    simulation in the tests). Two design variables, three indexes.
ZDT1
    Zitzler, Deb & Thiele (2000): two objectives, front ``f2 = 1 - sqrt(f1)``.
DTLZ2
    Deb, Thiele, Laumanns & Zitzler (2002): ``M`` objectives (default 3), front
    the positive orthant of the unit sphere.

:data:`PROBLEMS` maps the names to the classes.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import ConfigError, suggest
from .simulate.base import Condition, Index, Model
from .doe import simplex_lattice
from .space import DesignSpace, Variable
from .vehicle.road import ISO8608_CLASSES, ISO8608_REFERENCE_FREQUENCY

__all__ = ["DTLZ2", "PROBLEMS", "ZDT1", "LinearQuarterCar", "problem"]


def _positive(where: str, name: str, value: object, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not math.isfinite(float(value)) or float(value) <= 0:
        raise ConfigError(f"{where}: {name} must be a positive number in {unit}, got {value!r}")
    return float(value)


def _range(where: str, name: str, value: object, unit: str) -> tuple[float, float]:
    try:
        lower, upper = (float(v) for v in value)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        raise ConfigError(f"{where}: {name} must be a pair (lower, upper) in {unit}, got {value!r}") from None
    if not (math.isfinite(lower) and math.isfinite(upper) and 0 < lower < upper):
        raise ConfigError(f"{where}: {name} must satisfy 0 < lower < upper (in {unit}), got {value!r}"
                          + (" - did you swap the bounds?" if lower > upper > 0 else ""))
    return lower, upper


def _count(where: str, name: str, value: object, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or int(value) < minimum:
        raise ConfigError(f"{where}: {name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _road_roughness(where: str, road_class: object) -> float:
    """Gd(n0) in m³ from an ISO 8608 class letter or a positive number."""
    if isinstance(road_class, str):
        key = road_class.strip().upper()
        if key in ISO8608_CLASSES:
            return ISO8608_CLASSES[key].mean
        raise ConfigError(f"{where}: road_class must be one of {', '.join(ISO8608_CLASSES)} or Gd(n0) in m³ "
                          f"(e.g. 256e-6), got {road_class!r}{suggest(key, ISO8608_CLASSES)}")
    return _positive(where, "road_class", road_class, "m³ (Gd(n0))")


# ============================================================================ linear quarter car
_QC_INDEXES = (
    Index("body_acc_rms", "m/s^2", "min", "RMS body vertical acceleration, unweighted (discomfort)"),
    Index("tyre_force_rms", "N", "min", "RMS of the dynamic tyre force (road holding)"),
    Index("travel_rms", "m", "min", "RMS suspension travel (working space)"),
)


class LinearQuarterCar(Model):
    """The linear 2-DOF quarter car on white road velocity, solved exactly.

    Parameters
    ----------
    sprung_mass : float, kg, keyword-only
        ``m_s``, default 354 kg (front corner, docs/physics.md §2.7).
    unsprung_mass : float, kg, keyword-only
        ``m_u``, default 40 kg.
    tyre_stiffness : float, N/m, keyword-only
        ``k_t``, default 230 kN/m (205/55 R16, docs/physics.md §1.6).
    speed_kmh : float, km/h, keyword-only
        Vehicle speed ``V``; default 60 km/h. The condition is named
        ``random_<speed rounded to km/h>`` (``random_60``).
    road_class : str or float, keyword-only
        ISO 8608 class letter (its geometric mean ``Gd(n0)``) or ``Gd(n0)`` in
        m³; default "C" (256e-6 m³).
    spring_stiffness_range : (float, float), N/mm, keyword-only
        Range of the design variable ``spring_stiffness`` (wheel rate ``k_s``);
        default 10-60 N/mm, reference 24.13 N/mm (the midpoint if outside).
    damping_range : (float, float), N·s/m, keyword-only
        Range of the design variable ``damping`` (``c``, at the wheel); default
        500-6000 N·s/m, reference 1800 N·s/m (the midpoint if outside).

    Notes
    -----
    **Equations.** Displacements from static equilibrium, z up, road ``z_r``::

        m_s z̈_s = -k_s (z_s - z_u) - c (ż_s - ż_u)
        m_u z̈_u =  k_s (z_s - z_u) + c (ż_s - ż_u) - k_t (z_u - z_r)

    State ``x = [z_s - z_u, ż_s, z_u - z_r, ż_u]`` (relative displacements, so
    that the state is stationary under a random-walk road), input the road
    velocity ``ż_r``: ``ẋ = A x + B ż_r`` with ``B = [0, 0, -1, 0]``. Outputs:
    body acceleration ``z̈_s = (-k_s x1 - c x2 + c x4) / m_s``, dynamic tyre
    force ``k_t x3`` (sign irrelevant for an RMS), travel ``x1``. The tyre never
    lifts off (linear model).

    **Road (ISO 8608, w = 2).** The one-sided displacement PSD in spatial
    frequency ``n`` (cycles/m) is ``Gd(n) = Gd(n0) (n0/n)²``, ``n0 = 0.1``.
    In time frequency ``f = V n`` (Hz) the one-sided PSD of ``z_r`` is
    ``Gd(f/V)/V``, and of ``ż_r = (2π f) z_r``::

        G_ż(f) = (2π f)² Gd(f/V) / V = (2π n0)² Gd(n0) V      [(m/s)²/Hz, one-sided, white]

    **White-noise intensity.** A white noise whose one-sided PSD is ``G`` per
    Hz has the two-sided PSD ``G/2`` per Hz on ``(-∞, ∞)``, hence the
    autocorrelation ``E[w(t) w(t+τ)] = W δ(τ)`` with ``W = G/2`` (``= π S₀`` for
    a two-sided PSD ``S₀`` per rad/s). Here ``W = 2π² n0² Gd(n0) V`` (m²/s). The
    stationary covariance ``P`` solves ``A P + P Aᵀ + W B Bᵀ = 0``; a discrete
    sequence held over steps ``Δt`` needs the variance ``W/Δt`` (docs/physics.md §1.5).
    Both the quadrature of ``Gd(n)`` times the displacement transfer function
    and a time-domain simulation confirm it in the tests.

    **Closed form** (solving the Lyapunov equation symbolically; ``M = m_s + m_u``;
    it agrees with Gobbi & Mastinu, JSV 245(3), 2001)::

        σ²(z̈_s)   = W (k_t c² + M k_s²) / (2 c m_s²)
        σ²(F_t)   = W [k_t M² c² + M³ k_s² - 2 k_s k_t m_s m_u M + k_t² m_s² m_u] / (2 c m_s²)
        σ²(travel) = W M / (2 c)

    Consequences the tests check: the travel depends on the damping only (not on
    ``k_s`` or ``k_t``); the body acceleration is least at ``c = k_s √(M/k_t)``;
    the tyre force is least at ``k_s = k_t m_s m_u / M²`` (20.98 N/mm with the
    defaults), whatever the damping. The acceleration is unweighted and grows
    without bound with ``c`` (the ``k_t c`` term: a white velocity has power at
    every frequency), so it is a ranking index, not an ISO 2631 value.
    """

    name = "linear_quarter_car"
    preferred_batch_size = 4096

    def __init__(self, *, sprung_mass: float = 354.0, unsprung_mass: float = 40.0,
                 tyre_stiffness: float = 230e3, speed_kmh: float = 60.0, road_class: str | float = "C",
                 spring_stiffness_range: tuple[float, float] = (10.0, 60.0),
                 damping_range: tuple[float, float] = (500.0, 6000.0)) -> None:
        where = "LinearQuarterCar"
        self.sprung_mass = _positive(where, "sprung_mass", sprung_mass, "kg")
        self.unsprung_mass = _positive(where, "unsprung_mass", unsprung_mass, "kg")
        self.tyre_stiffness = _positive(where, "tyre_stiffness", tyre_stiffness, "N/m")
        self.speed_kmh = _positive(where, "speed_kmh", speed_kmh, "km/h")
        self.road_class = road_class
        self.road_roughness = _road_roughness(where, road_class)
        k_lo, k_hi = _range(where, "spring_stiffness_range", spring_stiffness_range, "N/mm")
        c_lo, c_hi = _range(where, "damping_range", damping_range, "N*s/m")
        k_ref = 24.13 if k_lo <= 24.13 <= k_hi else 0.5 * (k_lo + k_hi)
        c_ref = 1800.0 if c_lo <= 1800.0 <= c_hi else 0.5 * (c_lo + c_hi)
        self.space = DesignSpace((
            Variable("spring_stiffness", k_lo, k_hi, k_ref, "N/mm", "suspension wheel rate k_s", 1000.0),
            Variable("damping", c_lo, c_hi, c_ref, "N*s/m", "linear damping c at the wheel", 1.0),
        ))
        v = self.speed_kmh
        self.conditions = (Condition(
            f"random_{round(v)}", _QC_INDEXES,
            f"ISO 8608 road Gd(n0) = {self.road_roughness:g} m^3 at {v:g} km/h, white road velocity",
            {"kind": "white_velocity", "speed_kmh": v, "road_roughness": self.road_roughness},
        ),)

    # -- books ---------------------------------------------------------------------
    @property
    def speed(self) -> float:
        """Vehicle speed ``V`` in m/s."""
        return self.speed_kmh / 3.6

    @property
    def road_velocity_psd(self) -> float:
        """One-sided PSD of the road velocity, ``(2π n0)² Gd(n0) V``, in (m/s)²/Hz."""
        return (2.0 * math.pi * ISO8608_REFERENCE_FREQUENCY) ** 2 * self.road_roughness * self.speed

    @property
    def noise_intensity(self) -> float:
        """``W`` of ``E[ż_r(t) ż_r(t+τ)] = W δ(τ)``: half the one-sided PSD, in m²/s."""
        return 0.5 * self.road_velocity_psd

    def parameters(self) -> dict:
        return {"equations": 1, "sprung_mass": self.sprung_mass, "unsprung_mass": self.unsprung_mass,
                "tyre_stiffness": self.tyre_stiffness, "speed_kmh": self.speed_kmh,
                "road_roughness": self.road_roughness}

    # -- physics -------------------------------------------------------------------
    def _si(self, X: np.ndarray, where: str) -> tuple[np.ndarray, np.ndarray]:
        """``k_s`` (N/m) and ``c`` (N·s/m) of designs; ranges not enforced, values must be finite."""
        si = self.space.to_si(X)
        if not np.isfinite(si).all() or (si[:, 0] < 0).any() or (si[:, 1] < 0).any():
            raise ConfigError(f"{self.name}.{where}: X must hold finite, non-negative spring_stiffness "
                              f"and damping values")
        return si[:, 0], si[:, 1]

    def state_space(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """State matrices of designs (ranges not enforced, so ``damping = 0`` is allowed).

        Parameters
        ----------
        X : ndarray of shape (n_designs, 2)
            ``spring_stiffness`` (N/mm), ``damping`` (N·s/m).

        Returns
        -------
        A : ndarray of shape (n_designs, 4, 4)
            For the state ``[z_s - z_u, ż_s, z_u - z_r, ż_u]`` (m, m/s, m, m/s).
        B : ndarray of shape (4,)
            Input: the road velocity ``ż_r`` (m/s).
        C : ndarray of shape (n_designs, 3, 4)
            Outputs in the order of the indexes: body acceleration (m/s²),
            dynamic tyre force (N), travel (m); no direct feed-through.
        """
        k, c = self._si(X, "state_space")
        ms, mu, kt = self.sprung_mass, self.unsprung_mass, self.tyre_stiffness
        n = k.shape[0]
        A = np.zeros((n, 4, 4))
        A[:, 0, 1], A[:, 0, 3] = 1.0, -1.0
        A[:, 1, 0], A[:, 1, 1], A[:, 1, 3] = -k / ms, -c / ms, c / ms
        A[:, 2, 3] = 1.0
        A[:, 3, 0], A[:, 3, 1], A[:, 3, 2], A[:, 3, 3] = k / mu, c / mu, -kt / mu, -c / mu
        B = np.array([0.0, 0.0, -1.0, 0.0])
        C = np.zeros((n, 3, 4))
        C[:, 0, :] = A[:, 1, :]
        C[:, 1, 2] = kt
        C[:, 2, 0] = 1.0
        return A, B, C

    def covariance(self, X: np.ndarray) -> np.ndarray:
        """Stationary state covariance from the Lyapunov equation ``A P + P Aᵀ + W B Bᵀ = 0``.

        Parameters
        ----------
        X : ndarray of shape (n_designs, 2)
            Designs with ``damping > 0``.

        Returns
        -------
        P : ndarray of shape (n_designs, 4, 4)
            Units of the state products (m², m²/s, ...).
        """
        from scipy.linalg import solve_continuous_lyapunov

        A, B, _ = self.state_space(X)
        Q = self.noise_intensity * np.outer(B, B)
        # a loop: ~20 µs per design, enough for checks; the closed form serves studies
        return np.stack([solve_continuous_lyapunov(a, -Q) for a in A]) if len(A) else np.zeros((0, 4, 4))

    def rms(self, X: np.ndarray, *, method: str = "closed_form") -> np.ndarray:
        """RMS values of the three indexes.

        Parameters
        ----------
        X : ndarray of shape (n_designs, 2)
            ``spring_stiffness`` (N/mm), ``damping`` (N·s/m > 0); ranges not enforced.
        method : {"closed_form", "lyapunov"}, keyword-only
            The closed form (vectorised) or the numerical Lyapunov solution.

        Returns
        -------
        ndarray of shape (n_designs, 3)
            ``body_acc_rms`` (m/s²), ``tyre_force_rms`` (N), ``travel_rms`` (m).
        """
        if method == "lyapunov":
            _, _, C = self.state_space(X)
            P = self.covariance(X)
            return np.sqrt(np.einsum("nia,nab,nib->ni", C, P, C))
        if method != "closed_form":
            raise ConfigError(f"{self.name}.rms: method must be 'closed_form' or 'lyapunov', got {method!r}")
        k, c = self._si(X, "rms")
        ms, mu, kt, W = self.sprung_mass, self.unsprung_mass, self.tyre_stiffness, self.noise_intensity
        M = ms + mu
        with np.errstate(divide="ignore"):
            acc = W * (kt * c**2 + M * k**2) / (2.0 * c * ms**2)
            tyre = W * (kt * M**2 * c**2 + M**3 * k**2 - 2.0 * k * kt * ms * mu * M + kt**2 * ms**2 * mu) \
                / (2.0 * c * ms**2)
            travel = W * M / (2.0 * c) * np.ones_like(k)
        return np.sqrt(np.column_stack([acc, tyre, travel]))

    def _evaluate(self, X: np.ndarray, condition: Condition) -> np.ndarray:
        return self.rms(X)

    # -- known answers --------------------------------------------------------------
    @property
    def tyre_optimal_stiffness(self) -> float:
        """``k_s = k_t m_s m_u / (m_s + m_u)²`` (N/mm): least tyre force at any damping."""
        ms, mu = self.sprung_mass, self.unsprung_mass
        return self.tyre_stiffness * ms * mu / (ms + mu) ** 2 / 1000.0

    def comfort_optimal_damping(self, spring_stiffness: np.ndarray | float) -> np.ndarray:
        """``c = k_s √((m_s + m_u)/k_t)`` (N·s/m): least body acceleration at a given stiffness (N/mm)."""
        k = np.asarray(spring_stiffness, dtype=float) * 1000.0
        return k * np.sqrt((self.sprung_mass + self.unsprung_mass) / self.tyre_stiffness)

    def exact_front(self, n: int = 301) -> tuple[np.ndarray, np.ndarray]:
        """The Pareto-optimal designs by dense exact evaluation on an ``n × n`` grid.

        The three indexes are exact (closed form); the front is the
        non-dominated subset of the grid, so it is exact at the grid's
        resolution. The Pareto set is two-dimensional: ``k_s`` from the lower
        bound up to :attr:`tyre_optimal_stiffness`, and ``c`` above the
        acceleration/tyre-force trade-off curve (see the tests).

        Parameters
        ----------
        n : int
            Grid points per variable (>= 2); 301 gives about 9·10⁴ designs.

        Returns
        -------
        X_front : ndarray of shape (n_front, 2)
            Pareto-optimal designs in the variables' units.
        F_front : ndarray of shape (n_front, 3)
            Their indexes (all minimised).
        """
        from .pareto import nondominated

        n = _count(f"{self.name}.exact_front", "n", n, 2)
        k = np.linspace(self.space.lower[0], self.space.upper[0], n)
        c = np.linspace(self.space.lower[1], self.space.upper[1], n)
        X = np.column_stack([g.ravel() for g in np.meshgrid(k, c, indexing="ij")])
        F = self.rms(X)
        mask = nondominated(F)
        return X[mask], F[mask]


# ============================================================================ ZDT1 and DTLZ2
def _unit_space(n_vars: int) -> DesignSpace:
    return DesignSpace(tuple(Variable(f"x{i + 1}", 0.0, 1.0, 0.5, "-", f"variable {i + 1}") for i in range(n_vars)))


class ZDT1(Model):
    """ZDT1 (Zitzler, Deb & Thiele 2000): two objectives, convex front.

    ``f1 = x1``, ``g = 1 + 9 Σ_{i>=2} x_i / (n - 1)``, ``f2 = g (1 - √(f1/g))``,
    ``x_i ∈ [0, 1]``. The Pareto set is ``x_2 = ... = x_n = 0``, the front
    ``f2 = 1 - √f1`` for ``f1 ∈ [0, 1]``.

    Parameters
    ----------
    n_vars : int, keyword-only
        Number of variables (>= 2); default 6 (the original paper uses 30).
    """

    name = "zdt1"
    preferred_batch_size = 4096

    def __init__(self, *, n_vars: int = 6) -> None:
        self.n_vars = _count("ZDT1", "n_vars", n_vars, 2)
        self.space = _unit_space(self.n_vars)
        self.conditions = (Condition("", (Index("f1", "-", "min", "first objective"),
                                          Index("f2", "-", "min", "second objective")), "ZDT1"),)

    def parameters(self) -> dict:
        return {"n_vars": self.n_vars}

    def _evaluate(self, X: np.ndarray, condition: Condition) -> np.ndarray:
        f1 = X[:, 0]
        g = 1.0 + 9.0 * X[:, 1:].sum(axis=1) / (self.n_vars - 1)
        return np.column_stack([f1, g * (1.0 - np.sqrt(f1 / g))])

    def exact_front(self, n_points: int = 101) -> tuple[np.ndarray, np.ndarray]:
        """``n_points`` Pareto-optimal designs, evenly spaced in ``f1``.

        Returns
        -------
        X_front : ndarray of shape (n_points, n_vars)
        F_front : ndarray of shape (n_points, 2)
            ``f2 = 1 - √f1``.
        """
        n_points = _count("ZDT1.exact_front", "n_points", n_points, 2)
        X = np.zeros((n_points, self.n_vars))
        X[:, 0] = np.linspace(0.0, 1.0, n_points)
        return X, self._evaluate(X, self.conditions[0])


class DTLZ2(Model):
    """DTLZ2 (Deb, Thiele, Laumanns & Zitzler 2002): a spherical front.

    With ``M`` objectives, ``θ_i = x_i π/2`` and ``g = Σ_{i>=M} (x_i - 0.5)²``::

        f_1 = (1 + g) cos θ_1 ... cos θ_{M-2} cos θ_{M-1}
        f_2 = (1 + g) cos θ_1 ... cos θ_{M-2} sin θ_{M-1}
        ...
        f_M = (1 + g) sin θ_1

    so ``‖f‖ = 1 + g``. The Pareto set is ``x_M = ... = x_n = 0.5``, the front
    the part of the unit sphere in the positive orthant.

    Parameters
    ----------
    n_vars : int, keyword-only
        Number of variables (>= n_objectives); default 12 (``k = 10``, as
        recommended for three objectives).
    n_objectives : int, keyword-only
        ``M`` (>= 2); default 3.
    """

    name = "dtlz2"
    preferred_batch_size = 4096

    def __init__(self, *, n_vars: int = 12, n_objectives: int = 3) -> None:
        self.n_objectives = _count("DTLZ2", "n_objectives", n_objectives, 2)
        self.n_vars = _count("DTLZ2", "n_vars", n_vars, self.n_objectives)
        self.space = _unit_space(self.n_vars)
        indexes = tuple(Index(f"f{j + 1}", "-", "min", f"objective {j + 1}") for j in range(self.n_objectives))
        self.conditions = (Condition("", indexes, "DTLZ2"),)

    def parameters(self) -> dict:
        return {"n_vars": self.n_vars, "n_objectives": self.n_objectives}

    def _evaluate(self, X: np.ndarray, condition: Condition) -> np.ndarray:
        M = self.n_objectives
        g = ((X[:, M - 1:] - 0.5) ** 2).sum(axis=1)
        theta = X[:, : M - 1] * (math.pi / 2.0)
        F = np.repeat((1.0 + g)[:, None], M, axis=1)
        for j in range(M):  # f_{j+1}: cosines of θ_1..θ_{M-1-j}, times sin θ_{M-j} unless j = 0
            F[:, j] *= np.prod(np.cos(theta[:, : M - 1 - j]), axis=1)
            if j > 0:
                F[:, j] *= np.sin(theta[:, M - 1 - j])
        return F

    def exact_front(self, n_points: int = 105) -> tuple[np.ndarray, np.ndarray]:
        """Pareto-optimal designs on the Das-Dennis lattice, projected onto the sphere.

        Parameters
        ----------
        n_points : int
            Upper bound on the number of points: the finest lattice (``H``
            divisions, ``C(H + M - 1, M - 1)`` points) that does not exceed it;
            the default 105 is ``H = 13`` for three objectives.

        Returns
        -------
        X_front : ndarray of shape (n_front, n_vars)
        F_front : ndarray of shape (n_front, n_objectives)
            ``‖f‖ = 1``, ``f >= 0``.
        """
        M = self.n_objectives
        n_points = _count("DTLZ2.exact_front", "n_points", n_points, M)
        H = 1
        while math.comb(H + 1 + M - 1, M - 1) <= n_points:
            H += 1
        W = simplex_lattice(M, H)
        U = W / np.linalg.norm(W, axis=1, keepdims=True)
        X = np.full((U.shape[0], self.n_vars), 0.5)
        for i in range(M - 1):  # θ_{i+1} = atan2(f_{M-i}, ‖f_1..f_{M-i-1}‖)
            X[:, i] = np.arctan2(U[:, M - 1 - i], np.linalg.norm(U[:, : M - 1 - i], axis=1)) / (math.pi / 2.0)
        X[:, : M - 1] = np.clip(X[:, : M - 1], 0.0, 1.0)
        return X, self._evaluate(X, self.conditions[0])


#: The shipped problems by name.
PROBLEMS: dict[str, type[Model]] = {
    "linear_quarter_car": LinearQuarterCar,
    "zdt1": ZDT1,
    "dtlz2": DTLZ2,
}


def problem(name: str, **options: object) -> Model:
    """Build the problem *name* with keyword *options*; a ConfigError lists the valid names."""
    try:
        cls = PROBLEMS[name]
    except KeyError:
        raise ConfigError(f"problems: unknown problem {name!r}{suggest(name, PROBLEMS)}; "
                          f"problems are {', '.join(PROBLEMS)}") from None
    return cls(**options)
