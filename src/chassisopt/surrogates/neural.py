"""Multi-layer perceptron: all outputs from one network, early stopping, optional ensemble.

A small numpy/scipy implementation rather than scikit-learn's ``MLPRegressor``,
chosen by measurement. The training sets of a study are small (hundreds to
~1000 runs), where a full-batch quasi-Newton fit (L-BFGS-B on the exact
gradient) beats stochastic Adam, and the decisive part is the L2 penalty: the
best one differs by 10^3 between 6 and 36 variables. ``alpha="auto"`` follows
a path of decreasing penalties, each stage warm-started and early-stopped on
held-out runs. scikit-learn offers early stopping only with its stochastic
solvers and no such path. Validation mean |%err| on the benchmark problem
(``benchmarks/bench_surrogates.py``, 8 outputs, 1000 validation designs, one
core):

==================  ============================  ============================
d, runs             sklearn Adam + early stop /   this module, default
                    sklearn L-BFGS (64, 64)       (128,), alpha="auto"
==================  ============================  ============================
6, 256              0.96 % / 0.24 %  (1-2 s)      0.10 %  (5 s)
6, 1024             0.92 % / 0.16 %  (1-2 s)      0.07 %  (13 s)
36, 1024            5.2 % / 7.1 %    (0.4-2.5 s)  0.93 %  (11 s)
==================  ============================  ============================

(with one fixed penalty, 1e-4, our own L-BFGS + early stopping also stalls at
5.2 % for d = 36.) The weights are plain arrays (saved to ``.npz``) and fit and
predict share one numpy forward pass.

Early stopping: a ``validation_fraction`` of the runs is held out; after each
L-BFGS-B iteration the held-out mean squared error is computed and the best
weights are kept; a stage stops after ``n_iter_no_change`` iterations
without improvement. Each ensemble member has its own seed - its own initial
weights *and* its own held-out runs - so together the members use every run.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import numpy as np
from scipy import optimize

from ..errors import ConfigError
from .base import Surrogate

__all__ = ["NeuralSurrogate", "ACTIVATIONS", "ALPHA_PATH"]

ACTIVATIONS = ("tanh", "relu")
#: Penalties tried, in this order, by ``alpha="auto"``.
ALPHA_PATH = tuple(float(a) for a in np.logspace(1.0, -5.0, 13))


def _activate(Z: np.ndarray, activation: str) -> np.ndarray:
    """Activation in place."""
    if activation == "tanh":
        return np.tanh(Z, out=Z)
    return np.maximum(Z, 0.0, out=Z)


def _forward(V: np.ndarray, weights: Sequence[np.ndarray], biases: Sequence[np.ndarray],
             activation: str) -> np.ndarray:
    A = V
    last = len(weights) - 1
    for i, (W, b) in enumerate(zip(weights, biases)):
        Z = A @ W
        Z += b
        A = Z if i == last else _activate(Z, activation)
    return A


class _Network:
    """Flat parameter vector <-> layers, loss and gradient for L-BFGS-B."""

    def __init__(self, sizes: Sequence[int], activation: str, alpha: float):
        self.sizes = list(sizes)
        self.activation = activation
        self.alpha = alpha
        self.shapes = [(a, b) for a, b in zip(self.sizes[:-1], self.sizes[1:])]
        self.offsets = [0]
        for a, b in self.shapes:
            self.offsets.append(self.offsets[-1] + a * b + b)

    @property
    def n_params(self) -> int:
        return self.offsets[-1]

    def unpack(self, theta: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
        Ws, bs = [], []
        for (a, b), o in zip(self.shapes, self.offsets):
            Ws.append(theta[o:o + a * b].reshape(a, b))
            bs.append(theta[o + a * b:o + a * b + b])
        return Ws, bs

    def init(self, rng: np.random.Generator) -> np.ndarray:
        theta = np.zeros(self.n_params)
        Ws, _ = self.unpack(theta)
        gain = 6.0 if self.activation == "tanh" else 12.0  # Glorot uniform; He-like for relu
        for W in Ws:
            a, b = W.shape
            lim = math.sqrt(gain / (a + b))
            W[...] = rng.uniform(-lim, lim, size=(a, b))
        return theta

    def loss_grad(self, theta: np.ndarray, V: np.ndarray, Z: np.ndarray) -> tuple[float, np.ndarray]:
        """``J = sum(r^2) / (2 n k) + alpha / (2 n) * sum(W^2)`` and its gradient."""
        Ws, bs = self.unpack(theta)
        n, k = Z.shape
        acts = [V]
        A = V
        last = len(Ws) - 1
        for i, (W, b) in enumerate(zip(Ws, bs)):
            H = A @ W
            H += b
            A = H if i == last else _activate(H, self.activation)
            acts.append(A)
        resid = acts[-1] - Z
        penalty = sum(float(np.vdot(W, W)) for W in Ws)
        loss = 0.5 * float(np.vdot(resid, resid)) / (n * k) + 0.5 * self.alpha * penalty / n
        grad = np.empty_like(theta)
        gWs, gbs = self.unpack(grad)
        delta = resid / (n * k)
        for i in range(last, -1, -1):
            np.matmul(acts[i].T, delta, out=gWs[i])
            gWs[i] += (self.alpha / n) * Ws[i]
            gbs[i][...] = delta.sum(axis=0)
            if i:
                delta = delta @ Ws[i].T
                if self.activation == "tanh":
                    delta *= 1.0 - acts[i] * acts[i]
                else:
                    delta *= acts[i] > 0
        return loss, grad


class NeuralSurrogate(Surrogate):
    """Multi-output multi-layer perceptron (one network predicts every output).

    Parameters
    ----------
    hidden_layer_sizes : sequence of int, default (128,)
        Neurons per hidden layer.
    activation : {"tanh", "relu"}, default "tanh"
        Hidden activation; ``tanh`` suits smooth responses.
    alpha : float or "auto", default "auto"
        L2 penalty on the weights, ``alpha / (2 n) * sum(W^2)``. ``"auto"``
        follows a path of decreasing penalties (``ALPHA_PATH``: 10 down to
        1e-5), each stage warm-started from the best weights of the one
        before and early-stopped on the held-out runs; the path ends after
        two stages that do not lower the held-out error by 1 %, and the best
        weights met on it are kept (``alpha_`` says at which penalty).
    max_iter : int, default 1000
        L-BFGS-B iterations at most per stage (per ensemble member).
    validation_fraction : float, default 0.15
        Share of the runs held out for early stopping; 0 switches early
        stopping off (then all ``max_iter`` iterations run; needs a number as
        ``alpha``).
    n_iter_no_change : int, default 100
        Iterations without a better held-out error before a stage stops.
    n_ensemble : int, default 1
        Networks trained from different seeds; the prediction is their mean
        and ``predict(..., return_std=True)`` returns their standard deviation
        (needs ``n_ensemble >= 2``).
    random_state : None or int, default None
        Seed of the initial weights and of the held-out split; an int makes
        ``fit`` deterministic.

    Attributes
    ----------
    coefs_ : list of list of ndarray
        ``coefs_[m][l]`` of shape (fan_in, fan_out): weights of layer l of member m.
    intercepts_ : list of list of ndarray
        ``intercepts_[m][l]`` of shape (fan_out,).
    n_iter_ : ndarray of int of shape (n_ensemble,)
        Iterations run by each member.
    best_validation_loss_ : ndarray of shape (n_ensemble,)
        Held-out mean squared error (standardised outputs) of the kept weights
        (NaN without early stopping).
    alpha_ : ndarray of shape (n_ensemble,)
        Penalty at which each member's kept weights were found.
    """

    kind: ClassVar[str] = "neural"
    prediction_cost: ClassVar[int] = 2
    supports_std: ClassVar[bool] = True
    predict_chunk_size: ClassVar[int] = 32768

    def __init__(self, *, hidden_layer_sizes: Sequence[int] = (128,), activation: str = "tanh",
                 alpha: float | str = "auto", max_iter: int = 1000, validation_fraction: float = 0.15,
                 n_iter_no_change: int = 100, n_ensemble: int = 1, random_state: int | None = None) -> None:
        self.hidden_layer_sizes = hidden_layer_sizes
        self.activation = activation
        self.alpha = alpha
        self.max_iter = max_iter
        self.validation_fraction = validation_fraction
        self.n_iter_no_change = n_iter_no_change
        self.n_ensemble = n_ensemble
        self.random_state = random_state

    @classmethod
    def _minimum_runs(cls, d: int) -> int:
        return 10

    def _check_params(self) -> list[int]:
        name = type(self).__name__
        sizes = self.hidden_layer_sizes
        if isinstance(sizes, (int, np.integer)):
            sizes = (sizes,)
        if not isinstance(sizes, Sequence) or not sizes or not all(
                isinstance(s, (int, np.integer)) and not isinstance(s, bool) and s > 0 for s in sizes):
            raise ConfigError(f"{name}: hidden_layer_sizes must be a non-empty sequence of positive integers, "
                              f"got {self.hidden_layer_sizes!r}")
        if self.activation not in ACTIVATIONS:
            raise ConfigError(f"{name}: activation must be one of {', '.join(ACTIVATIONS)}, got {self.activation!r}")
        if self.alpha == "auto":
            if not self.validation_fraction:
                raise ConfigError(f"{name}: alpha='auto' needs held-out runs; got validation_fraction="
                                  f"{self.validation_fraction!r}, expected e.g. 0.15 (or pass a number as alpha)")
        elif isinstance(self.alpha, bool) or not isinstance(self.alpha, (int, float)) or not 0 <= self.alpha < math.inf:
            raise ConfigError(f"{name}: alpha must be 'auto' or a number >= 0, got {self.alpha!r}")
        if not isinstance(self.validation_fraction, (int, float)) or not 0 <= self.validation_fraction < 0.5:
            raise ConfigError(f"{name}: validation_fraction must be in [0, 0.5), got {self.validation_fraction!r}")
        for attr in ("max_iter", "n_iter_no_change", "n_ensemble"):
            v = getattr(self, attr)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise ConfigError(f"{name}: {attr} must be a positive integer, got {v!r}")
        return [int(s) for s in sizes]

    def _fit(self, U: np.ndarray, Z: np.ndarray) -> None:
        hidden = self._check_params()
        n, d = U.shape
        k = Z.shape[1]
        V = 2.0 * U - 1.0
        path = ALPHA_PATH if self.alpha == "auto" else (float(self.alpha),)
        net = _Network([d, *hidden, k], self.activation, path[0])
        seeds = np.random.SeedSequence(self.random_state).spawn(int(self.n_ensemble))
        n_val = max(1, int(round(self.validation_fraction * n))) if self.validation_fraction > 0 else 0
        coefs, intercepts, n_iter, best_val, alphas = [], [], [], [], []
        for seed in seeds:
            rng = np.random.default_rng(seed)
            theta = net.init(rng)
            if n_val:
                perm = rng.permutation(n)
                val, tr = perm[:n_val], perm[n_val:]
                data = (V[tr], Z[tr], V[val], Z[val])
            else:
                data = (V, Z, None, None)
            best = (np.inf, theta, path[0])
            iters, worse = 0, 0
            for alpha in path:
                net.alpha = alpha
                theta, it, vloss = self._train(net, theta, *data)
                iters += it
                if not vloss < best[0]:
                    worse += 1
                else:
                    worse = 0 if vloss < 0.99 * best[0] else worse + 1
                    best = (vloss, theta, alpha)
                if worse >= 2:
                    break
            if not n_val:
                best = (float("nan"), theta, path[0])
            Ws, bs = net.unpack(best[1])
            coefs.append([W.copy() for W in Ws])
            intercepts.append([b.copy() for b in bs])
            n_iter.append(iters)
            best_val.append(best[0])
            alphas.append(best[2])
        self.coefs_ = coefs
        self.intercepts_ = intercepts
        self.n_iter_ = np.array(n_iter, dtype=np.int64)
        self.best_validation_loss_ = np.array(best_val, dtype=float)
        self.alpha_ = np.array(alphas, dtype=float)

    def _train(self, net: _Network, theta0: np.ndarray, V: np.ndarray, Z: np.ndarray,
               V_val: np.ndarray | None, Z_val: np.ndarray | None) -> tuple[np.ndarray, int, float]:
        """One L-BFGS-B run from theta0; returns the weights with the best held-out error."""

        def held_out_loss(theta: np.ndarray) -> float:
            Ws, bs = net.unpack(theta)
            r = _forward(V_val, Ws, bs, net.activation) - Z_val
            return float(np.mean(r * r))

        state = {"best": theta0.copy(), "since": 0, "iter": 0,
                 "best_loss": np.inf if V_val is None else held_out_loss(theta0)}
        patience = int(self.n_iter_no_change)

        def callback(intermediate_result: optimize.OptimizeResult) -> None:
            state["iter"] += 1
            if V_val is None:
                return
            loss = held_out_loss(intermediate_result.x)
            if loss < state["best_loss"]:
                state["best"], state["best_loss"], state["since"] = intermediate_result.x.copy(), loss, 0
            else:
                state["since"] += 1
                if state["since"] >= patience:
                    raise StopIteration

        res = optimize.minimize(net.loss_grad, theta0, args=(V, Z), jac=True, method="L-BFGS-B",
                                callback=callback,
                                options={"maxiter": int(self.max_iter), "maxfun": 2 * int(self.max_iter),
                                         "ftol": 0.0, "gtol": 1e-10})
        if V_val is None:
            return res.x, state["iter"], float("nan")
        return state["best"], state["iter"], state["best_loss"]

    def _cv_params(self) -> dict[str, Any]:
        # refits of a cross-validation keep the fitted weight decay: each fold trains once at that
        # alpha instead of walking the whole alpha path again
        if self.alpha != "auto":
            return {}
        return {"alpha": float(np.median(self.alpha_))}

    def _std_available(self) -> bool:
        return int(self.n_ensemble) >= 2

    def _std_unavailable_reason(self) -> str:
        return f"a single network (n_ensemble={self.n_ensemble}); use n_ensemble >= 2 for an ensemble std"

    def _predict(self, U: np.ndarray, return_std: bool) -> tuple[np.ndarray, np.ndarray | None]:
        V = 2.0 * U - 1.0
        preds = [_forward(V, Ws, bs, self.activation) for Ws, bs in zip(self.coefs_, self.intercepts_)]
        if len(preds) == 1:
            mean = preds[0]
            return mean, (np.zeros_like(mean) if return_std else None)
        stack = np.stack(preds)
        mean = stack.mean(axis=0)
        return mean, (stack.std(axis=0, ddof=1) if return_std else None)

    def _get_state(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        arrays: dict[str, np.ndarray] = {}
        for m, (Ws, bs) in enumerate(zip(self.coefs_, self.intercepts_)):
            for layer, (W, b) in enumerate(zip(Ws, bs)):
                arrays[f"coef_{m}_{layer}"] = W
                arrays[f"intercept_{m}_{layer}"] = b
        arrays["n_iter_"] = self.n_iter_
        arrays["best_validation_loss_"] = self.best_validation_loss_
        arrays["alpha_"] = self.alpha_
        return arrays, {"n_members": len(self.coefs_), "n_layers": len(self.coefs_[0])}

    def _set_state(self, arrays: Mapping[str, np.ndarray], info: Mapping[str, Any]) -> None:
        n_members, n_layers = int(info["n_members"]), int(info["n_layers"])
        self.coefs_ = [[arrays[f"coef_{m}_{i}"] for i in range(n_layers)] for m in range(n_members)]
        self.intercepts_ = [[arrays[f"intercept_{m}_{i}"] for i in range(n_layers)] for m in range(n_members)]
        self.n_iter_ = arrays["n_iter_"]
        self.best_validation_loss_ = arrays["best_validation_loss_"]
        self.alpha_ = arrays["alpha_"]
