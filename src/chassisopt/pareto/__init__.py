"""Pareto-optimal designs: filtering, streaming archive, quality indicators, ranking.

Everything here *minimises* and takes rows as points: ``F`` has shape
``(n_designs, n_objectives)``. Turn a maximised index into a minimised one
(negate it) before calling.

Dominance (the seed's definition (4)): design ``a`` dominates design ``b`` when
``a`` is no worse in every objective (``a_j <= b_j``) and strictly better in at
least one (``a_j < b_j``). A design is Pareto-optimal (non-dominated) when no
other design of the set dominates it.

Conventions shared by every function:

* a row holding a NaN is a failed evaluation: it is never non-dominated and
  never dominates anything (it is simply left out);
* ``+inf`` and ``-inf`` are ordinary, ordered values;
* exact duplicates of a non-dominated design do not dominate each other; by
  default only the *first* of them (lowest row index) is kept, so that the
  front holds each objective vector once. ``keep_duplicates=True`` keeps all.

Functions
---------
nondominated        mask of the Pareto-optimal rows (exact; fast for 10^6 rows)
ParetoArchive       the same, streamed chunk by chunk with bounded memory
hypervolume         dominated volume up to a reference point (moocore)
igd, igd_plus       inverted generational distance to a known front
k_optimality        ranking inside a many-objective front (objectives that may be dropped)
knee_point          the design farthest below the hyperplane through the extreme designs
compromise          the design closest to the ideal point in normalised objectives
crowding_distance   NSGA-II crowding distance

How :func:`nondominated` is fast
--------------------------------
Up to five objectives, and beyond twelve, the exact work is done by
moocore's ``is_nondominated`` (Kung et al.'s algorithm, ``O(n log n)`` for 2-3
objectives, ``O(n log^(k-2) n)`` beyond), which spends most of its time on points that are
dominated anyway. An exact, vectorised *pre-filter* removes most of those
first: a few "pivot" designs are picked from random samples of the data (the
greedy best cover of a sample by the sample's own front) and every row that a
pivot beats *strictly in every objective* is discarded (a pivot is a real row,
so those rows are dominated). Rounds repeat on the survivors while a sample
says a round pays for itself; on data where dominated points are only
dominated by close neighbours (a thin front) the first sample says so and the
pre-filter stops at a cost of a few per cent. For four or more objectives the
survivors reach moocore sorted by their first objective, which makes its
recursion cache-friendly (measured: 3-15 % faster from 10^5 to 10^6 points).
The sampling uses a fixed internal seed: the result never depends on it, only
the running time could.

From six to twelve objectives (and 10^5 rows), moocore's cost grows steeply
with the number of objectives and much of it is spent on the front itself (on the
benchmark's 10-objective data, 10^6 rows with a 338 714-row front, moocore
took 18.5 s on the front alone and 33.5 s on all rows, wall clock on a loaded
2-core machine), which no pre-filter removes, so the filter is our own:

1. rows are sorted by their sum (a dominating row never has a higher one)
   and exact copies are set aside, each behind its first row;
2. the front of the 1 000, then of the 10 000 lowest-sum rows serves as
   pivots: every row a pivot dominates is dropped (98 % of the dominated
   rows of that data);
3. every survivor is compared with the survivors, in groups: one bit per
   objective (below a quartile of the group's rows or not) gives each row a
   code, and a row can only dominate rows whose bits it all holds, so a group
   meets only the compatible groups; groups are split again until small,
   then compared by blocks of vectorised ``<=`` over all objectives, each
   block cut to the candidates of no higher sum and below the block's largest
   value in every objective.

Beyond twelve objectives nearly every row of such data is on the front and
moocore is faster again (see ``_GROUPED_MAX_OBJECTIVES``). The grouped filter
needs only numpy; the result is exactly moocore's (same mask, same rule for
copies, tested against it and against brute force). A :class:`ParetoArchive`
update takes the same path and compares its front, whose rows do not dominate
each other, only with the new rows.

Measured with ``benchmarks/bench_pareto.py --libs ours,moocore --clock cpu``
(CPU seconds on a loaded 2-core machine, ``front`` data, 10^6 rows): 0.050 vs
moocore's 0.26 at 3 objectives, 0.63 vs 1.34 at 5, 9.4 vs 23.3 at 10 (a
338 714-row front). Streaming the first 3 x 10^5 of those 10-objective rows
through a :class:`ParetoArchive` in chunks of 10^5: 5.5 s, against 7.8 s with
the pre-filter + moocore path.
"""

from .archive import ParetoArchive
from .filter import nondominated
from .indicators import hypervolume, igd, igd_plus
from .ranking import compromise, crowding_distance, k_optimality, knee_point

__all__ = [
    "nondominated",
    "ParetoArchive",
    "hypervolume",
    "igd",
    "igd_plus",
    "k_optimality",
    "knee_point",
    "compromise",
    "crowding_distance",
]
