"""Designs of experiments over a :class:`~chassisopt.space.DesignSpace`.

Thin over :mod:`scipy.stats.qmc`: Sobol (LPτ, optionally Owen-scrambled),
Latin hypercube and Halton, in the unit cube, scaled to the variables' ranges.
:func:`design_of_experiments` returns the training set, a validation set drawn
from its own sequence (never overlapping the training set) and the reference
design together.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.stats import qmc

from .errors import ConfigError
from .space import DesignSpace

__all__ = ["sample", "Design", "design_of_experiments", "METHODS", "simplex_lattice"]

METHODS = ("sobol", "lhs", "halton")
Method = Literal["sobol", "lhs", "halton"]


def _engine(method: str, d: int, scramble: bool, rng: np.random.Generator) -> qmc.QMCEngine:
    if method == "sobol":
        return qmc.Sobol(d, scramble=scramble, rng=rng)
    if method == "halton":
        return qmc.Halton(d, scramble=scramble, rng=rng)
    if method == "lhs":
        return qmc.LatinHypercube(d, rng=rng)
    raise ConfigError(f"doe.method: {method!r} is not one of {', '.join(METHODS)}")


def sample(space: DesignSpace, n: int, *, method: Method = "sobol", scramble: bool = True,
           skip: int = 0, rng: int | np.random.Generator | None = None) -> np.ndarray:
    """Draw *n* designs that fill *space* uniformly.

    Parameters
    ----------
    space : DesignSpace
    n : int
        Number of designs; for Sobol a power of two keeps the balance
        properties of the sequence (a warning says so otherwise).
    method : {"sobol", "lhs", "halton"}
    scramble : bool
        Owen scrambling (Sobol) or random permutations (Halton). Without it the
        sequence is the classical LPτ one and ``rng`` is unused.
    skip : int
        Points of the sequence to skip first (unscrambled Sobol: the origin).
    rng : None, int or numpy.random.Generator, keyword-only

    Returns
    -------
    X : ndarray of shape (n, n_vars)
        Designs in the variables' units.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ConfigError(f"doe.n: must be a positive integer, got {n!r}")
    rng = np.random.default_rng(rng)
    engine = _engine(method, len(space), scramble, rng)
    if method == "sobol" and n & (n - 1):
        warnings.warn(f"doe.n = {n} is not a power of two; the Sobol sequence loses its balance "
                      f"properties (use {1 << int(np.ceil(np.log2(n)))})", stacklevel=2)
    if skip:
        engine.fast_forward(skip)
    with warnings.catch_warnings():
        # scipy repeats the power-of-two warning; ours above says what to do
        warnings.simplefilter("ignore", UserWarning)
        U = engine.random(n)
    return space.from_unit(U)


@dataclass(frozen=True)
class Design:
    """The designs a study simulates.

    Attributes
    ----------
    train : ndarray of shape (n_train, n_vars)
    validation : ndarray of shape (n_validation, n_vars)
    reference : ndarray of shape (1, n_vars)
    """

    train: np.ndarray
    validation: np.ndarray
    reference: np.ndarray

    def roles(self) -> list[tuple[str, np.ndarray]]:
        """``[("reference", X), ("train", X), ("validation", X)]``."""
        return [("reference", self.reference), ("train", self.train), ("validation", self.validation)]


def design_of_experiments(space: DesignSpace, n: int, *, validation: int = 0, method: Method = "sobol",
                          scramble: bool = True, rng: int | np.random.Generator | None = None) -> Design:
    """Training set, validation set and reference design of a study.

    The validation set comes from an independent sequence (its own scrambling
    seed, or for an unscrambled Sobol the continuation after the training
    points), so no validation design repeats a training design.
    """
    if isinstance(validation, bool) or not isinstance(validation, (int, np.integer)) or validation < 0:
        raise ConfigError(f"doe.validation: must be a non-negative integer, got {validation!r}")
    train_rng, valid_rng = np.random.default_rng(rng).spawn(2)
    train = sample(space, n, method=method, scramble=scramble, rng=train_rng)
    if validation:
        if scramble or method == "lhs":
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)
                valid = sample(space, validation, method=method, scramble=scramble, rng=valid_rng)
        else:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)
                valid = sample(space, validation, method=method, scramble=False, skip=n)
        # an exact repeat is practically impossible with scrambling; make it impossible
        train_rows = {row.tobytes() for row in train}
        keep = np.array([row.tobytes() not in train_rows for row in valid])
        valid = valid[keep]
    else:
        valid = np.empty((0, len(space)))
    return Design(train=train, validation=valid, reference=space.reference)


def simplex_lattice(n_objectives: int, divisions: int) -> np.ndarray:
    """The Das–Dennis lattice: the points of the simplex ``Σ w = 1, w >= 0`` whose coordinates are
    multiples of ``1/divisions``, ``C(divisions + n_objectives - 1, n_objectives - 1)`` rows.

    The reference directions of a many-objective search and the exact fronts of the known-answer
    problems are drawn from it.
    """
    import itertools

    rows = []
    for bars in itertools.combinations(range(divisions + n_objectives - 1), n_objectives - 1):
        edges = (-1, *bars, divisions + n_objectives - 1)
        rows.append([edges[i + 1] - edges[i] - 1 for i in range(n_objectives)])
    return np.array(rows, dtype=float) / divisions
