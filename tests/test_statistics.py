"""The doctests of srhc_drake.analysis.statistics (Clopper–Pearson, exact sums, summaries) run as tests."""

import doctest

import srhc_drake.analysis.statistics as st


def test_statistics_doctests():
    res = doctest.testmod(st)
    assert res.attempted >= 4 and res.failed == 0
