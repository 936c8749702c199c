"""Kriging: an anisotropic Gaussian process fitted by maximum likelihood.

The model of each standardised output ``z_j`` is

    z_j(x) = f(x)^T beta_j + eps_j(x),   cov(eps_j(x), eps_j(x')) = sigma_j^2 (r(x, x'; l) + tau delta)

with a trend basis ``f`` (zero, constant, linear or pure quadratic), an anisotropic
correlation ``r`` (Matérn 5/2 or squared exponential, one length scale ``l_i``
per design variable on the unit cube) and a nugget ``tau`` relative to the
process variance. ``beta_j`` (generalised least squares) and ``sigma_j^2`` are
profiled out in closed form, so the likelihood depends only on the length
scales and the nugget.

Why it is fast enough for the paper's size (1000 runs, 36 variables, 27
outputs): with ``hyperparameters="shared"`` all outputs share ``l`` and
``tau`` (each keeps its own ``sigma_j^2`` and ``beta_j``), so one Cholesky
factor of the n x n correlation matrix serves every output - the outputs only
change the right-hand sides. The concentrated log-likelihood

    L = -n/2 sum_j log sigma_j^2 - k/2 log|R|

has the analytic gradient

    dL/dtheta = 1/2 tr(W dR/dtheta),   W = sum_j alpha_j alpha_j^T / sigma_j^2 - k R^-1,

(``alpha_j = R^-1 (z_j - F beta_j)``), and for an ARD kernel
``dR/dlog l_m = G o D_m / l_m^2`` with ``G = -r'(s)/s`` and ``D_m`` the squared
differences in variable m, so the whole gradient costs two matrix products,
not d of them: ``sum_ab H_ab D_m,ab = 2 (u_m^2 . H1 - u_m^T H u_m)`` with
``H = W o G``. One likelihood evaluation is a Cholesky, an inverse and a few
n^2 d products (0.12 s for n = 1024, d = 36, 27 outputs on one core); L-BFGS-B needs
one to a few hundred of them per start.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import numpy as np
from scipy import linalg, optimize
from scipy.linalg import lapack

from ..errors import ConfigError
from .base import Surrogate

__all__ = ["KrigingSurrogate", "KERNELS", "TRENDS"]

KERNELS = ("matern52", "squared_exponential")
TRENDS = ("zero", "constant", "linear", "pure_quadratic")
_HYPER = ("shared", "per_output")
_SQRT5 = math.sqrt(5.0)
_FAILED = 1e10  # objective returned where the correlation matrix is not positive definite


# --------------------------------------------------------------------------- kernels
def _right_terms(B: np.ndarray) -> np.ndarray:
    """The rows of *B* augmented as ``[b, 1, |b|^2]``: the right-hand factor of :func:`_sq_dist`."""
    b = np.einsum("ij,ij->i", B, B)[:, None]
    return np.hstack([B, np.ones_like(b), b])


def _sq_dist(A: np.ndarray, B: np.ndarray | None = None, *, right: np.ndarray | None = None) -> np.ndarray:
    """Squared Euclidean distances between rows, shape (len(A), len(B)).

    ``|a|^2 + |b|^2 - 2 a.b`` as one matrix product of augmented arrays, so
    the (len(A), len(B)) result is written once and clipped once. *right* is
    ``_right_terms(B)`` computed beforehand (the training side of a prediction).
    """
    a = np.einsum("ij,ij->i", A, A)[:, None]
    A_aug = np.hstack([-2.0 * A, a, np.ones_like(a)])
    S2 = A_aug @ (_right_terms(B) if right is None else right).T
    np.maximum(S2, 0.0, out=S2)
    return S2


def _correlation(S2: np.ndarray, kernel: str, *, with_grad: bool = False
                 ) -> tuple[np.ndarray, np.ndarray | None]:
    """Correlation r(s) from squared scaled distances, and ``G = -r'(s)/s`` if asked.

    Works in place on ``S2`` (which is consumed); few passes over the array, as
    this is where prediction of 10^6 candidates spends its time.
    """
    if kernel == "matern52":
        # r = (1 + t + t^2/3) e^-t with t = sqrt(5) s
        r = S2 * (5.0 / 3.0)          # t^2 / 3
        t = np.sqrt(S2, out=S2)
        t *= _SQRT5
        r += t
        r += 1.0
        G = t + 1.0 if with_grad else None  # -r'(s)/s = 5/3 (1 + t) e^-t
        np.negative(t, out=t)
        E = np.exp(t, out=t)
        r *= E
        if G is not None:
            G *= E
            G *= 5.0 / 3.0
        return r, G
    # squared exponential: r = exp(-s^2/2), -r'(s)/s = r
    S2 *= -0.5
    r = np.exp(S2, out=S2)
    return r, (r.copy() if with_grad else None)


def _trend_basis(V: np.ndarray, trend: str) -> np.ndarray:
    if trend == "zero":
        return np.zeros((V.shape[0], 0))
    if trend == "constant":
        return np.ones((V.shape[0], 1))
    if trend == "pure_quadratic":
        return np.hstack([np.ones((V.shape[0], 1)), V, V * V])
    return np.hstack([np.ones((V.shape[0], 1)), V])


# --------------------------------------------------------------------------- likelihood
class _Likelihood:
    """Concentrated negative log-likelihood (per run and output) and its gradient."""

    def __init__(self, V: np.ndarray, Z: np.ndarray, F: np.ndarray, kernel: str, nugget: float | None):
        self.V, self.Z, self.F, self.kernel = V, Z, F, kernel
        self.nugget = nugget  # None: estimated (last entry of theta)
        self.V2 = V * V
        self.n, self.k = Z.shape

    def split(self, theta: np.ndarray) -> tuple[np.ndarray, float]:
        if self.nugget is None:
            return np.exp(theta[:-1]), float(np.exp(theta[-1]))
        return np.exp(theta), float(self.nugget)

    def factor(self, ell: np.ndarray, tau: float, *, with_grad: bool) -> dict[str, Any] | None:
        """Cholesky factor and profiled parameters at (ell, tau); None if not positive definite."""
        Vs = self.V / ell
        S2 = _sq_dist(Vs, Vs)
        R, G = _correlation(S2, self.kernel, with_grad=with_grad)
        R[np.diag_indices_from(R)] = 1.0 + tau
        L, info = lapack.dpotrf(R, lower=1, clean=1, overwrite_a=1)
        if info != 0:
            return None
        n, k = self.n, self.k
        RinvZ = linalg.cho_solve((L, True), self.Z, check_finite=False)
        F = self.F
        if F.shape[1]:
            RinvF = linalg.cho_solve((L, True), F, check_finite=False)
            M = F.T @ RinvF
            try:
                beta = np.linalg.solve(M, F.T @ RinvZ)
            except np.linalg.LinAlgError:
                return None
            alpha = RinvZ - RinvF @ beta
            resid = self.Z - F @ beta
        else:
            beta = np.zeros((0, k))
            alpha, resid = RinvZ, self.Z
        sigma2 = np.einsum("ij,ij->j", resid, alpha) / n
        # a constant output has zero residual: floor keeps log finite, its gradient is zero
        sigma2 = np.maximum(sigma2, 1e-12)
        diag = np.diagonal(L)
        if not np.all(diag > 0):
            return None
        logdet = 2.0 * np.sum(np.log(diag))
        nll = 0.5 * n * np.sum(np.log(sigma2)) + 0.5 * k * logdet
        return {"L": L, "G": G, "alpha": alpha, "beta": beta, "sigma2": sigma2, "nll": nll}

    def __call__(self, theta: np.ndarray) -> tuple[float, np.ndarray]:
        ell, tau = self.split(theta)
        st = self.factor(ell, tau, with_grad=True)
        if st is None or not np.isfinite(st["nll"]):
            return _FAILED, np.zeros_like(theta)
        n, k = self.n, self.k
        Rinv, info = lapack.dpotri(st["L"], lower=1)
        if info != 0:
            return _FAILED, np.zeros_like(theta)
        # dpotri fills the lower triangle; the upper one holds the zeros of the cleaned factor
        diag_inv = np.diagonal(Rinv).copy()
        Rinv += Rinv.T
        Rinv[np.diag_indices_from(Rinv)] = diag_inv
        a = st["alpha"]
        W = (a / st["sigma2"]) @ a.T
        Rinv *= k
        W -= Rinv
        H = W * st["G"]
        h = H.sum(axis=1)
        HV = H @ self.V
        grad_ell = (h @ self.V2 - np.einsum("ij,ij->j", self.V, HV)) / (ell * ell)
        grad = -grad_ell
        if self.nugget is None:
            grad = np.append(grad, -0.5 * tau * np.trace(W))
        scale = 1.0 / (n * k)
        return st["nll"] * scale, grad * scale


# --------------------------------------------------------------------------- estimator
class KrigingSurrogate(Surrogate):
    """Kriging (Gaussian-process regression) with anisotropic length scales.

    Parameters
    ----------
    kernel : {"matern52", "squared_exponential"}, default "matern52"
        Correlation family. Matérn 5/2 (twice differentiable) is the robust
        default for simulation outputs; the squared exponential suits very
        smooth responses and is more prone to ill-conditioning.
    hyperparameters : {"shared", "per_output"}, default "shared"
        ``"shared"``: one set of length scales and nugget for all (standardised)
        outputs, one Cholesky factor - the fast choice for tens of outputs.
        ``"per_output"``: the shared fit first, then a likelihood maximisation
        per output started from it (no restarts) - more accurate when the
        outputs depend on different variables; costs about k / 2 to k shared fits.
    trend : {"zero", "constant", "linear", "pure_quadratic"}, default "constant"
        Regression part, estimated by generalised least squares
        (``"constant"`` is ordinary kriging, ``"linear"`` universal kriging,
        ``"pure_quadratic"`` adds each variable's square without the products:
        ``2 d + 1`` terms, so a curvature toward an optimum inside the box
        carries beyond the runs instead of falling back to the linear trend).
    nugget : float or "estimate", default "estimate"
        Variance of an uncorrelated term relative to the process variance.
        A tiny fixed value (1e-10) makes the surrogate interpolate the runs;
        ``"estimate"`` fits it by maximum likelihood within ``nugget_bounds``
        (simulation noise, e.g. from a fixed-step integrator). After a fit with
        ``optimize=False`` a sequence (one per hyper-parameter group) is accepted.
    nugget_bounds : (float, float), default (1e-10, 1e-2)
    length_scale : None, float or array-like of shape (n_vars,) or (n_groups, n_vars)
        Starting length scales on the unit cube (None: ``sqrt(n_vars / 6)``, a
        typical distance between designs), or the fixed values when
        ``optimize=False``.
    length_scale_bounds : (float, float), default (1e-2, 1e2)
        Bounds of each length scale, unit cube.
    optimize : bool, default True
        Maximise the likelihood; False keeps ``length_scale`` and ``nugget``.
    n_restarts : int, default 2
        Extra L-BFGS-B starts from random length scales (log-uniform within a
        factor e^1.5 of the first start), drawn from ``random_state``.
    max_iter : int, default 200
        L-BFGS-B iterations per start.
    random_state : None or int, default None
        Seed of the restarts; an int makes ``fit`` deterministic.

    Attributes
    ----------
    length_scales_ : ndarray of shape (n_groups, n_vars)
        Fitted length scales (unit cube); ``n_groups`` is 1 (shared) or n_outputs.
    nuggets_ : ndarray of shape (n_groups,)
    groups_ : ndarray of int of shape (n_outputs,)
        Hyper-parameter group of each output.
    sigma2_ : ndarray of shape (n_outputs,)
        Process variance of each standardised output.
    beta_ : ndarray of shape (n_trend, n_outputs)
    alpha_ : ndarray of shape (n_samples, n_outputs)
        ``R^-1 (z - F beta)``: the weights of the correlation vector in the mean.
    log_likelihood_ : ndarray of shape (n_groups,)
        Concentrated log-likelihood (without the constant term) at the optimum.
    n_evaluations_ : int
        Likelihood evaluations spent by the optimiser.
    """

    kind: ClassVar[str] = "kriging"
    prediction_cost: ClassVar[int] = 3
    supports_std: ClassVar[bool] = True
    analytic_gradient: ClassVar[bool] = True
    predict_chunk_size: ClassVar[int] = 256  # an (m, n_runs) kernel block that stays in cache

    def __init__(self, *, kernel: str = "matern52", hyperparameters: str = "shared", trend: str = "constant",
                 nugget: float | str | Sequence[float] = "estimate",
                 nugget_bounds: tuple[float, float] = (1e-10, 1e-2),
                 length_scale: float | Sequence[float] | None = None,
                 length_scale_bounds: tuple[float, float] = (1e-2, 1e2),
                 optimize: bool = True, n_restarts: int = 2, max_iter: int = 200,
                 random_state: int | None = None) -> None:
        self.kernel = kernel
        self.hyperparameters = hyperparameters
        self.trend = trend
        self.nugget = nugget
        self.nugget_bounds = nugget_bounds
        self.length_scale = length_scale
        self.length_scale_bounds = length_scale_bounds
        self.optimize = optimize
        self.n_restarts = n_restarts
        self.max_iter = max_iter
        self.random_state = random_state

    @classmethod
    def _minimum_runs(cls, d: int) -> int:
        return d + 1

    # ---------------------------------------------------------------- checks
    def _check_params(self, d: int, k: int) -> None:
        name = type(self).__name__
        for attr, choices in (("kernel", KERNELS), ("trend", TRENDS), ("hyperparameters", _HYPER)):
            value = getattr(self, attr)
            if value not in choices:
                raise ConfigError(f"{name}: {attr} must be one of {', '.join(choices)}, got {value!r}")
        for attr in ("nugget_bounds", "length_scale_bounds"):
            b = getattr(self, attr)
            if not (isinstance(b, Sequence) and len(b) == 2 and all(isinstance(v, (int, float)) for v in b)
                    and 0 < b[0] < b[1] < math.inf):
                raise ConfigError(f"{name}: {attr} must be (low, high) with 0 < low < high, got {b!r}")
        for attr in ("n_restarts", "max_iter"):
            v = getattr(self, attr)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < (1 if attr == "max_iter" else 0):
                raise ConfigError(f"{name}: {attr} must be a non-negative integer, got {v!r}")
        if not (isinstance(self.nugget, str) and self.nugget == "estimate"):
            nug = np.asarray(self.nugget, dtype=float) if not isinstance(self.nugget, str) else np.array(np.nan)
            if not (np.all(np.isfinite(nug)) and np.all(nug >= 0)) or nug.ndim > 1:
                raise ConfigError(f"{name}: nugget must be 'estimate' or a number >= 0, got {self.nugget!r}")
        if isinstance(self.nugget, str) and not self.optimize:
            raise ConfigError(f"{name}: nugget='estimate' needs optimize=True; pass a number as nugget")
        if not self.optimize and self.length_scale is None:
            raise ConfigError(f"{name}: optimize=False needs length_scale; got None")

    def _groups(self, k: int) -> list[np.ndarray]:
        if self.hyperparameters == "shared":
            return [np.arange(k)]
        return [np.array([j]) for j in range(k)]

    @staticmethod
    def _per_group(value: Any, g: int, n_groups: int, width: int | None) -> Any:
        """Entry of a parameter given once or once per group."""
        arr = np.asarray(value, dtype=float)
        if width is None:  # a scalar per group
            return float(arr) if arr.ndim == 0 else float(arr[g] if arr.size == n_groups else arr.ravel()[0])
        if arr.ndim == 0:
            return np.full(width, float(arr))
        if arr.ndim == 1:
            return arr.copy()
        return arr[g].copy()

    # ---------------------------------------------------------------- fit
    def _fit(self, U: np.ndarray, Z: np.ndarray) -> None:
        n, d = U.shape
        k = Z.shape[1]
        self._check_params(d, k)
        groups = self._groups(k)
        n_groups = len(groups)
        if self.length_scale is not None:
            ls = np.asarray(self.length_scale, dtype=float)
            ok = ls.ndim == 0 or ls.shape == (d,) or ls.shape == (n_groups, d)
            if not ok or not np.all(np.isfinite(ls)) or not np.all(ls > 0):
                raise ConfigError(f"{type(self).__name__}: length_scale must be a positive number or have shape "
                                  f"({d},) or ({n_groups}, {d}), got {self.length_scale!r}")
        center = np.full(d, 0.5)  # distances do not change; centring steadies the gradient sums
        V = U - center
        F = _trend_basis(V, self.trend)
        p = F.shape[1]
        if n <= p:
            raise ConfigError(f"{type(self).__name__}: trend {self.trend!r} has {p} terms in {d} variables and "
                              f"needs more runs than terms, got {n}; use a simpler trend or more runs")
        rng = np.random.default_rng(self.random_state)
        lo_l, hi_l = (math.log(b) for b in self.length_scale_bounds)
        lo_t, hi_t = (math.log(b) for b in self.nugget_bounds)
        estimate_nugget = isinstance(self.nugget, str)

        length_scales = np.empty((n_groups, d))
        nuggets = np.empty(n_groups)
        L_all = np.empty((n_groups, n, n))
        Ft_all = np.empty((n_groups, n, p))
        Gc_all = np.empty((n_groups, p, p))
        alpha = np.empty((n, k))
        beta = np.empty((p, k))
        sigma2 = np.empty(k)
        loglik = np.empty(n_groups)
        n_eval = 0
        bounds = [(lo_l, hi_l)] * d + ([(lo_t, hi_t)] if estimate_nugget else [])
        shared_start = None
        if self.optimize and n_groups > 1 and self.length_scale is None:
            # per-output fits start from the shared optimum: one restarted fit for all outputs, then
            # one local refinement per output (far fewer evaluations than k restarted fits)
            like = _Likelihood(V, Z, F, self.kernel, None if estimate_nugget else
                               self._per_group(self.nugget, 0, n_groups, None))
            shared_start, nfev = self._maximise(like, self._first_start(d, None, estimate_nugget, bounds),
                                                bounds, d, int(self.n_restarts), rng)
            n_eval += nfev
        for g, cols in enumerate(groups):
            Zg = Z[:, cols]
            like = _Likelihood(V, Zg, F, self.kernel, None if estimate_nugget else
                               self._per_group(self.nugget, g, n_groups, None))
            ell0 = None if self.length_scale is None else self._per_group(self.length_scale, g, n_groups, d)
            if self.optimize:
                if shared_start is not None:
                    theta, nfev = self._maximise(like, shared_start, bounds, d, 0, rng)
                else:
                    theta, nfev = self._maximise(like, self._first_start(d, ell0, estimate_nugget, bounds),
                                                 bounds, d, int(self.n_restarts), rng)
                n_eval += nfev
                ell, tau = like.split(theta)
            else:
                ell, tau = np.clip(ell0, *self.length_scale_bounds), like.nugget
            st = like.factor(ell, tau, with_grad=False)
            if st is None:
                raise ConfigError(
                    f"{type(self).__name__}.fit: the correlation matrix is not positive definite "
                    f"(length scales {np.array2string(ell, precision=3)}, nugget {tau:g}); duplicate designs or "
                    f"a nugget too small: use nugget='estimate' or a larger nugget (e.g. 1e-8)")
            L = st["L"]
            length_scales[g], nuggets[g] = ell, tau
            L_all[g] = L
            if p:
                Ft = linalg.solve_triangular(L, F, lower=True, check_finite=False)
                Ft_all[g] = Ft
                Gc_all[g] = np.linalg.cholesky(Ft.T @ Ft)
            alpha[:, cols], beta[:, cols], sigma2[cols] = st["alpha"], st["beta"], st["sigma2"]
            loglik[g] = -st["nll"]
        self.length_scales_ = length_scales
        self.nuggets_ = nuggets
        self.groups_ = np.empty(k, dtype=np.int64)
        for g, cols in enumerate(groups):
            self.groups_[cols] = g
        self.sigma2_ = sigma2
        self.alpha_ = alpha
        self.beta_ = beta
        self.log_likelihood_ = loglik
        self.n_evaluations_ = n_eval
        self.X_fit_ = V
        self.L_ = L_all
        self.Ft_ = Ft_all
        self.Gc_ = Gc_all
        self.center_ = center

    def _first_start(self, d: int, ell0: np.ndarray | None, estimate_nugget: bool,
                     bounds: list[tuple[float, float]]) -> np.ndarray:
        """log length scales (a typical distance between designs unless given) [+ log nugget 1e-6]."""
        ell = np.full(d, math.sqrt(d / 6.0)) if ell0 is None else np.asarray(ell0, dtype=float)
        x0 = np.log(np.clip(ell, *self.length_scale_bounds))
        if estimate_nugget:
            x0 = np.append(x0, np.clip(math.log(1e-6), *bounds[-1]))
        return x0

    def _maximise(self, like: _Likelihood, first: np.ndarray, bounds: list[tuple[float, float]], d: int,
                  n_restarts: int, rng: np.random.Generator) -> tuple[np.ndarray, int]:
        """Best of L-BFGS-B runs from *first* and *n_restarts* random starts around it."""
        starts = [first]
        for _ in range(n_restarts):
            s = np.clip(first[:d] + rng.uniform(-1.5, 1.5, d), *bounds[0])
            if len(bounds) > d:
                s = np.append(s, rng.uniform(*bounds[-1]))
            starts.append(s)
        best, best_f, nfev = None, np.inf, 0
        for x0 in starts:
            f0, _ = like(x0)
            nfev += 1
            if f0 >= _FAILED:
                continue  # not positive definite at this start
            res = optimize.minimize(like, x0, jac=True, method="L-BFGS-B", bounds=bounds,
                                    options={"maxiter": int(self.max_iter)})
            nfev += int(res.nfev)
            if res.fun < best_f:
                best, best_f = res.x, float(res.fun)
        if best is None:
            raise ConfigError(f"{type(self).__name__}.fit: the correlation matrix is not positive definite at any "
                              f"start (duplicate designs?); use nugget='estimate' or a larger nugget")
        return best, nfev

    def _cv_params(self) -> dict[str, Any]:
        # refits of a cross-validation keep the fitted hyper-parameters (a k-fold then costs k Cholesky
        # factorisations, not k likelihood maximisations)
        return {"length_scale": self.length_scales_.tolist(), "nugget": self.nuggets_.tolist(),
                "optimize": False, "n_restarts": 0}

    # ---------------------------------------------------------------- predict
    def _right(self, g: int) -> np.ndarray:
        # the training side of the distances of hyper-parameter group g, once per fit (small
        # batches, as an optimiser's, otherwise spend most of their time recomputing it)
        cache = self.__dict__.setdefault("_right_terms_", {})
        if g not in cache:
            cache[g] = _right_terms(self.X_fit_ / self.length_scales_[g])
        return cache[g]

    def _predict(self, U: np.ndarray, return_std: bool) -> tuple[np.ndarray, np.ndarray | None]:
        return self._predict_outputs(U, return_std, np.arange(self.n_outputs_))

    def _predict_outputs(self, U: np.ndarray, return_std: bool, outputs: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray | None]:
        # only the hyper-parameter groups that hold the asked outputs are computed, each one whole,
        # so that an output comes out bit for bit as in the prediction of every output
        V = U - self.center_
        m = V.shape[0]
        f = _trend_basis(V, self.trend)
        trend = f @ self.beta_ if self.beta_.shape[0] else np.zeros((m, self.n_outputs_))
        mean = np.empty((m, len(outputs)))
        std = np.empty((m, len(outputs))) if return_std else None
        groups = self.groups_[outputs]
        for g in np.unique(groups):
            at = np.nonzero(groups == g)[0]
            members = np.nonzero(self.groups_ == g)[0]
            pick = np.searchsorted(members, outputs[at])
            ell = self.length_scales_[g]
            r, _ = _correlation(_sq_dist(V / ell, right=self._right(g)), self.kernel)
            mean[:, at] = (trend[:, members] + r @ self.alpha_[:, members])[:, pick]
            if return_std:
                v = linalg.solve_triangular(self.L_[g], r.T, lower=True, check_finite=False)
                var = 1.0 - np.einsum("ij,ij->j", v, v)
                if f.shape[1]:
                    u = self.Ft_[g].T @ v - f.T
                    w = linalg.solve_triangular(self.Gc_[g], u, lower=True, check_finite=False)
                    var += np.einsum("ij,ij->j", w, w)
                np.maximum(var, 0.0, out=var)
                std[:, at] = np.sqrt(var[:, None] * self.sigma2_[outputs[at]][None, :])
        return mean, std

    def output_groups(self) -> list[list[int]]:
        """The outputs that share a correlation pass: one group per set of fitted length scales."""
        return [np.nonzero(self.groups_ == g)[0].tolist() for g in range(self.length_scales_.shape[0])
                if (self.groups_ == g).any()]

    def _gradient(self, U: np.ndarray) -> np.ndarray:
        # ∂r(v, x_i)/∂v_l = -G_i (v_l - x_il) / ell_l^2 with G = -r'(s)/s: one correlation pass
        # and two products per group, against 2 d passes for central differences
        V = U - self.center_
        m, d = V.shape
        k = self.n_outputs_
        out = np.zeros((m, k, d))
        if self.trend == "linear":
            out += self.beta_[1:].T[None]
        elif self.trend == "pure_quadratic":
            out += self.beta_[1:d + 1].T[None] + 2.0 * self.beta_[d + 1:].T[None] * V[:, None, :]
        n = self.X_fit_.shape[0]
        for g in range(self.length_scales_.shape[0]):
            cols = np.nonzero(self.groups_ == g)[0]
            ell2 = self.length_scales_[g] ** 2
            ell = self.length_scales_[g]
            _, G = _correlation(_sq_dist(V / ell, right=self._right(g)), self.kernel, with_grad=True)
            alpha = self.alpha_[:, cols]
            GA = G @ alpha  # (m, kc)
            GX = (G @ (alpha[:, :, None] * self.X_fit_[:, None, :]).reshape(n, len(cols) * d)).reshape(m, len(cols), d)
            out[:, cols, :] -= (V[:, None, :] * GA[:, :, None] - GX) / ell2
        return out

    # ---------------------------------------------------------------- state
    def _get_state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        arrays = {name: getattr(self, name) for name in
                  ("length_scales_", "nuggets_", "groups_", "sigma2_", "alpha_", "beta_", "log_likelihood_",
                   "X_fit_", "L_", "Ft_", "Gc_", "center_")}
        return arrays, {"n_evaluations_": self.n_evaluations_}

    def _set_state(self, arrays: Mapping[str, np.ndarray], info: Mapping[str, Any]) -> None:
        self.__dict__.pop("_right_terms_", None)
        for name, value in arrays.items():
            setattr(self, name, value)
        self.n_evaluations_ = int(info["n_evaluations_"])
