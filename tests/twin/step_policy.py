"""A test policy of the one contract (drilltwin.control.policy): the applied command plus a fixed
step each control step, or always a given command."""

from drilltwin.control.envelope import Command
from drilltwin.control.policy import BasePolicy, Proposal


class StepPolicy(BasePolicy):
    name = "step"

    def __init__(self, step=(1e3, 0.0), fixed=None):
        super().__init__()
        self.step, self.fixed, self.current = step, fixed, None

    def start(self, now, reading, command):
        self.current = command

    def applied(self, command, accepted):
        self.current = command

    def propose(self, now, reading):
        if self.fixed is not None:
            return Proposal(self.fixed, "test: a fixed command")
        c = self.current
        return Proposal(Command(c.wob_n + self.step[0], c.rotary_speed_rad_s + self.step[1]), "test: one step up")
