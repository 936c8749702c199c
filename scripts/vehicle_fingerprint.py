"""SHA-256 fingerprints of the built-in vehicle models on a few seeded designs.

Evaluates every built-in vehicle model of :mod:`chassisopt.registry` in all its
running conditions on ``--n`` designs drawn uniformly (seeded) inside its design
space, and prints one SHA-256 per model over the result array ``Y``, the row
statuses and the design matrix. Two code versions that print the same hashes
compute bit-identical results, so the script guards refactorings of the
physics::

    python scripts/vehicle_fingerprint.py            # all vehicle models
    python scripts/vehicle_fingerprint.py quarter_car handling --n 2
"""

from __future__ import annotations

import argparse
import hashlib
import time

import numpy as np

from chassisopt.registry import build_builtin

VEHICLE_MODELS = (
    "quarter_car",
    "full_car_ride",
    "handling",
    "full_car",
    "engine_three_mounts",
    "engine_two_mounts_rod",
    "engine_three_mounts_rod",
)


def fingerprint(name: str, n_designs: int, seed: int) -> tuple[str, float, int]:
    """SHA-256 of model *name* on *n_designs* seeded designs, the seconds it took and the rows that succeeded."""
    model = build_builtin(name)
    rng = np.random.default_rng(seed)
    U = rng.random((n_designs, len(model.space)))
    X = model.space.from_unit(U)
    start = time.perf_counter()
    evaluation = model.evaluate_all(X)
    elapsed = time.perf_counter() - start
    digest = hashlib.sha256()
    digest.update(np.ascontiguousarray(X, dtype=np.float64).tobytes())
    digest.update(np.ascontiguousarray(evaluation.Y, dtype=np.float64).tobytes())
    digest.update("\n".join(map(str, evaluation.status)).encode())
    digest.update("\n".join(model.index_names).encode())
    return digest.hexdigest(), elapsed, int(evaluation.ok.sum())


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("models", nargs="*", default=list(VEHICLE_MODELS), help="registry names")
    parser.add_argument("--n", type=int, default=3, help="designs per model (default 3)")
    parser.add_argument("--seed", type=int, default=20261220, help="seed of the designs")
    args = parser.parse_args(argv)
    for name in args.models:
        digest, elapsed, ok = fingerprint(name, args.n, args.seed)
        print(f"{name:26s} {digest}  ({ok}/{args.n} rows ok, {elapsed:.1f} s)", flush=True)


if __name__ == "__main__":
    main()
