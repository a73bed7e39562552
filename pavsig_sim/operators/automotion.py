"""The paper's automotion sequencer (brachI/Oplexus motion sequencer driven by tokens).

One motion: move right at `automotion.speed` until a token; back off `automotion.backoff_deg`;
move left until a token; back off. The sequencer sees a token one control tick after it is
generated (the trial runner delivers tokens after this tick's command), and tokens that arrive
while it backs off are ignored, as the sequencer is then executing a position step. With
``automotion.reaction_delay_s`` > 0 the back-off starts that long after the token (a slower
sequencer); tokens while it is pending are ignored too.
"""

from __future__ import annotations

from pavsig_sim.core.config import AutomotionConfig
from pavsig_sim.core.protocol import DEG_PER_TICK, OperatorCommand, Token

# A back-off step is complete when the shoulder is this close to its goal (ticks), or after
# BACKOFF_TIMEOUT_S, whichever comes first (the servo's P control settles slowly at the end).
BACKOFF_TOLERANCE_TICKS = 6
BACKOFF_TIMEOUT_S = 3.0

_MOVES = ("right", "backoff_right", "left", "backoff_left")


class Automotion:
    """Scripted side-to-side motion that reverses on tokens."""

    def __init__(self, cfg: AutomotionConfig, min_ticks: int = 0, max_ticks: int = 4095) -> None:
        self._speed = cfg.speed
        self._min_ticks, self._max_ticks = min_ticks, max_ticks  # back-off goals stay inside
        self._backoff_ticks = round(cfg.backoff_deg / DEG_PER_TICK)
        self._phase = 0  # index into _MOVES
        self._token_pending = False
        self._goal: int | None = None
        self._phase_start_s = 0.0
        self._delay_s = cfg.reaction_delay_s
        self._act_at_s = 0.0  # when a pending token's back-off starts
        self.motions_done = 0

    @property
    def state(self) -> str:
        """Current phase name."""
        return _MOVES[self._phase]

    def perceive(self, t_s: float, token: Token) -> None:
        """Remember the token; it ends the current move at the next tick."""
        if self._phase in (0, 2) and not self._token_pending:
            self._token_pending = True
            self._act_at_s = t_s + self._delay_s

    def _next_phase(self, t_s: float) -> None:
        self._phase = (self._phase + 1) % 4
        self._phase_start_s = t_s
        self._token_pending = False
        if self._phase == 0:
            self.motions_done += 1

    def act(self, t_s: float, shoulder_ticks: int) -> OperatorCommand:
        """Velocity while moving; a position goal while backing off."""
        if self._phase in (0, 2) and self._token_pending and t_s >= self._act_at_s:
            sign = -1 if self._phase == 0 else 1  # back off away from the direction moved
            goal = shoulder_ticks + sign * self._backoff_ticks
            self._goal = min(max(goal, self._min_ticks), self._max_ticks)
            self._next_phase(t_s)
        elif self._phase in (1, 3):
            assert self._goal is not None
            done = abs(shoulder_ticks - self._goal) <= BACKOFF_TOLERANCE_TICKS
            if done or t_s - self._phase_start_s >= BACKOFF_TIMEOUT_S:
                self._next_phase(t_s)
        phase = self._phase
        if phase == 0:
            return OperatorCommand(float(self._speed), None, self._speed, "right")
        if phase == 2:
            return OperatorCommand(float(-self._speed), None, self._speed, "left")
        assert self._goal is not None
        return OperatorCommand(0.0, self._goal, self._speed, _MOVES[phase])
