"""Choosing the loop: candidate cycles, the period, the best seam (thesis III.5).

A loop ``start..stop`` plays frames start .. stop and jumps back to start;
its cost is ``D'[stop + 1, start]``, which in lag form (see
:mod:`videoloop.similarity.distance`) is ``B'[start, length]``. Its seam
ratio is that cost over the median filtered distance between consecutive
frames of the loop: 1.0 means the jump is as smooth as an ordinary step.

The period is chosen by structure, explicitly. The *lag profile* (a low
quantile of ``D'`` at each lag, in units of an ordinary step) has minima at
multiples of the motion's repeat. A biped's gait repeats, in silhouette,
every step, but its cycle is a whole stride (two steps: left and right); a
loop of one step swaps the legs at the seam. With ``gait='biped'`` the
first minimum is taken as a step and the cycle as twice it, unless the
profile also dips at half that lag (then the first minimum already is a
stride). With ``gait='any'`` the first minimum is the cycle. Either way two
cycles win over one only when their seam is clearly better.
"""

from .compound import CompoundLoop, compound_loop, schedule_transitions, stride_lengths_near, whole_strides
from .config import LoopCandidate, LoopConfig, PeriodEstimate, Selection, thesis_line
from .drawings import Drawings, DrawnCycle, select_drawn_loop, split_drawings
from .period import estimate_period, lag_profile
from .selection import best_loop_from_features, primitive_loops, select_loop

__all__ = [
    "LoopConfig",
    "LoopCandidate",
    "PeriodEstimate",
    "Selection",
    "thesis_line",
    "lag_profile",
    "estimate_period",
    "select_loop",
    "best_loop_from_features",
    "CompoundLoop",
    "schedule_transitions",
    "compound_loop",
    "whole_strides",
    "stride_lengths_near",
    "primitive_loops",
    "Drawings",
    "DrawnCycle",
    "split_drawings",
    "select_drawn_loop",
]
