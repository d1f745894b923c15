"""Issue 25, second round (items 11, 12 and the vehicle limits): the messages and numbers a user
sees tell the truth.

- ``keep_in_disc`` at a rate is refused because its goal is 0.1 from the wall and the design
  needs 0.12 there at any rate, not because of the recovery shell (item 11).
"""

from __future__ import annotations

import pytest

from srhc_drake.core.errors import PlanningError
from srhc_drake.sampled import design as sd
from srhc_drake.scenario.model import load_scenario


@pytest.mark.parametrize("rate", [50.0, 1e4])
def test_keep_in_disc_refusal_names_the_goal_not_the_shell(rate):
    sc = load_scenario("keep_in_disc")
    with pytest.raises(PlanningError) as info:
        sd.design_for_rate(sc, rate, 10.0)
    msg = str(info.value)
    assert "recovery shell w =" not in msg, msg
    assert "the goal is 0.1 from the workspace boundary" in msg, msg
    assert "no control rate fits" in msg, msg
    assert "0.12" in msg, msg
