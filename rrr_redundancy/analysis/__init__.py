"""
Analysis of recorded runs: bags from the mock or the test bed, into the paper's metrics.

:func:`read_bag` reads a rosbag2 bag (MCAP storage) as far as it can be read;
:func:`analyze_bag` finds its runs and measures each against the model's prediction;
:mod:`.report` writes the Markdown, the Fig. 4 analogue and the comparison of several bags
(Table II from measurements). The console script is ``rrr-analyze`` (:mod:`.cli`).
"""

from .bag import Bag, BagError, read_bag
from .run import analyze_bag, BagAnalysis, RunAnalysis

__all__ = ['analyze_bag', 'Bag', 'BagAnalysis', 'BagError', 'read_bag', 'RunAnalysis']
