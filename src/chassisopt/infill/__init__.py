"""Infill rounds: spend the exact runs where the surrogates' front is wrong or uncertain.

The one-shot method fits the surrogates once and verifies a spread of their
front. Infill rounds instead repeat, until a budget of exact runs is spent or
the predicted and verified fronts agree (:class:`StopCriterion`):

1. fit the surrogates to every successful exact run so far (warm-started from
   the previous round's hyper-parameters where the fit allows it, see
   :func:`kriging_fit`);
2. local steps: for a few directions of the objective space, the verified
   design best toward that direction is moved by
   :func:`chassisopt.optimise.refine` (achievement function, SLSQP) on the
   predicted means, at most ``local_radius`` in every variable, since far from
   the runs the surrogates extrapolate and an optimiser on them chases the
   extrapolation errors to the corners of the box;
3. global search: the Sobol candidate front (:func:`chassisopt.search.search`),
   NSGA-III from it (:func:`chassisopt.optimise.optimise`) on the predicted
   means and, where the surrogates give a standard deviation, on an optimistic
   bound (each objective ``kappa`` standard deviations better), so designs where
   the surrogates are uncertain compete with those predicted good;
4. where the decision lands: a share of the batch (``aim_share``) minimises the
   pick's own criterion (:class:`Aim`, an achievement function: the balanced
   pick's worst-case improvement over the reference design and the mean pick's
   mean improvement, half the share each, or the distance to an aspiration point)
   on the optimistic bound, with the constraints, from the predicted and the
   verified designs best by it;
5. the batch: the local steps and the aimed designs, then greedily the global design
   that adds the most hypervolume to the verified front and the designs
   already picked, among those within ``trust_radius`` (unit cube, every
   variable) of a verified front design (far from the runs, the designs
   predicted to add the most volume are mostly the surrogates' optimistic
   errors), with the reference point 1.1 times what the pool and the
   front reach (so that the front's extremes count; farthest-point spread in
   the objectives beyond 4 objectives, where the hypervolume is too costly, or
   when nothing adds any), never closer
   than ``min_spacing`` on the unit cube to a design already run. The split of
   the rest of the batch between local steps and global search follows each source's
   recent hypervolume gain per design (between a quarter and three quarters).

   With ``batch="coverage"`` there are no local steps, and the global designs are
   chosen instead to fill the largest gaps of the verified front: greedily, each the
   design that most lowers the mean distance from the predicted front (the
   Pareto-optimal Sobol candidates, joined by the optimiser's front where few of
   them lie ahead of the verified front) to the nearest verified or chosen design.

6. run the batch exactly, add it, and measure the round: hypervolume of the
   verified front and the verification error of the batch (what the round's
   surrogates predicted for the designs it ran, against the exact values);
   beyond 4 objectives the front is measured by what the decision would reach
   on it (:func:`front_scores`; with the decision's aim, :func:`pick_scores`: what
   its pick reaches among the rounds' designs) instead of a hypervolume.

A round depends only on the data before it (:class:`InfillState`: arrays, the
normalisation fixed at the start, the seed, the warm-start values, the sources'
gains), so a study can store every state and restart at the next round:
:func:`infill_round` is one round, :func:`infill` the loop, and calling the
rounds one by one gives what the loop gives.
"""

from .batch import kriging_fit
from .loop import infill, infill_round, pick_scores
from .state import (Aim, EvaluateFunction, FitFunction, InfillResult, InfillState, RoundResult, StopCriterion,
                    front_scores, start_infill, verified_front)

__all__ = [
    "Aim",
    "InfillResult",
    "InfillState",
    "RoundResult",
    "StopCriterion",
    "infill",
    "infill_round",
    "kriging_fit",
    "start_infill",
    "verified_front",
    "front_scores",
    "pick_scores",
    "FitFunction",
    "EvaluateFunction",
]
