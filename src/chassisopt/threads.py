"""How many threads the linear algebra uses."""

from __future__ import annotations

from typing import Any

__all__ = ["one_blas_thread"]


def one_blas_thread() -> Any:
    """A context in which BLAS runs on one thread.

    The surrogates' fits multiply small matrices (a few hundred runs by a few hundred
    weights or kernel columns), and an optimiser predicts populations of tens to hundreds
    of designs: there BLAS threads cost more in start-up and contention than they gain.
    Measured on 2 shared cores under load (load average 11), a neural network on 256 runs
    of 3 variables and 2 outputs fitted in 65.6 s with OpenBLAS's 2 threads and 4.5 s with
    one, a kriging model in 112 s and 2.5 s. On an idle machine, NSGA-III's 200 generations
    and the refinement on the body-suspension example's surrogates took 10.2 s with 2
    threads and 4.4 s with one.
    """
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1, user_api="blas")
