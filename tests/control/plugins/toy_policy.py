"""A toy policy in one file, as a user would write it (drilltwin.control.policy): hold 90 % of
the start WOB at the start speed. Loaded by path (load_plugin / --plugin), never imported."""

from drilltwin.control.envelope import Command
from drilltwin.control.policy import BasePolicy, Proposal, register


@register("toy-ninety")
class NinetyPercent(BasePolicy):
    def __init__(self, setup):
        super().__init__()
        start = setup.start
        self.target = Command(0.9 * start.wob_n, start.rotary_speed_rad_s)
        self.steps = 0

    def propose(self, now, reading):
        self.steps += 1
        return Proposal(self.target, "toy: 90 % of the start WOB")

    def report(self):
        return {"steps": self.steps}
