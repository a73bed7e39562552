"""The operators' sections: the automotion sequencer and the human model."""

from __future__ import annotations

from dataclasses import dataclass

from pavsig_sim.core.schema.leaf import _f

#: The human model's hypotheses (see :mod:`pavsig_sim.operators.human`).
CUE_POLICIES = ("every_cue", "refractory", "toward_cued_side")
ANTICIPATIONS = ("pause", "slow", "none")
RT_DISTRIBUTIONS = ("ex_gaussian", "fixed")
#: The person models (pavsig_sim/operators/human.py, pavsig_sim/operators/internal.py).
HUMAN_MODELS = ("internal", "reactive")
#: How the internal model's person holds the stick (pavsig_sim/operators/internal.py).
STICKS = ("full", "drawn")


@dataclass(frozen=True)
class AutomotionConfig:
    """The paper's motion sequencer."""

    speed: int = _f(
        40,
        "shoulder moving speed (speed units, 0.114 rpm each)",
        min=1,
        max=1023,
        unit="speed units",
        compiled="read",
    )
    backoff_deg: float = _f(
        8.0, "back-off after a token (deg)", min=0.0, min_open=True, unit="deg", compiled="read"
    )
    reaction_delay_s: float = _f(
        0.0,
        "time from a token to the start of the back-off it triggers (s); tokens while a "
        "back-off is pending or under way are ignored. 0 = at the next control tick, as the "
        "paper's sequencer ran inside the control loop; more models a slower sequencer (a "
        "study variable for the look-ahead study, no hardware figure)",
        min=0.0,
        max=10.0,
        unit="s",
        compiled="read",
    )
    poll_period_s: float = _f(
        0.0,
        "the sequencer acts on tokens on its own timer of this period (s), not in the "
        "control loop: a token waits for the timer's next firing (due every period from a "
        "phase drawn per trial, fired on timing.timer_granularity_s's ticks), then the next "
        "control tick backs off. 0 = at the next control tick, as brachI/Oplexus calls its "
        "motion sequencer inside the control loop (mainForm.cs UpdateState -> "
        "playMotionSequence); the paper's modified sequencer is not published, so a timer "
        "is a study variable: 0-0.05 s (e.g. a 15 ms System.Threading.Timer, as "
        "brachI/Oplexus uses for its UDP sender)",
        min=0.0,
        max=1.0,
        unit="s",
        compiled="read",
    )


@dataclass(frozen=True)
class HumanConfig:
    """A person who faces away and hears only the audio cue."""

    audio_delay_s: float = _f(
        0.035,
        "mean onset delay from token to sound (s; 20-50 ms wired)",
        min=0.0,
        unit="s",
        compiled="setup",
    )
    audio_jitter_s: float = _f(
        0.008, "sd of the audio onset delay (s)", min=0.0, unit="s", compiled="setup"
    )
    reaction_time_s: float = _f(
        0.18,
        "mean reaction time, ex-Gaussian (s)",
        min=0.0,
        min_open=True,
        unit="s",
        compiled="setup",
    )
    reaction_sd_s: float = _f(
        0.045, "sd of the reaction time (s)", min=0.0, unit="s", compiled="setup"
    )
    reaction_tau_s: float = _f(
        0.03, "exponential (tau) part of the ex-Gaussian (s)", min=0.0, unit="s", compiled="setup"
    )
    reversal_s: float = _f(
        0.15,
        "time for the stick to go from full one way to the other (s)",
        min=0.0,
        unit="s",
        compiled="setup",
    )
    speed_mean_units: float = _f(
        40.0,
        "mean shoulder speed the person holds (speed units)",
        min=1.0,
        unit="speed units",
        compiled="setup",
    )
    speed_sd_units: float = _f(
        8.0,
        "leg-to-leg sd of that speed (speed units; drawn once per leg). Not measured: an "
        "estimate of 20 % of the mean for a thumb-stick held by feel, 0-12 plausible; one "
        "velocity bin is 4.2 units. The paper: the human's motion is 'less regular than "
        "that of automated motion'",
        min=0.0,
        unit="speed units",
        compiled="setup",
    )
    pause_probability: float = _f(
        0.3,
        "chance of anticipating an extreme, per leg (see human.anticipation; estimate: "
        "'some of the motions' pause before the extreme in the paper's Fig. 4)",
        min=0.0,
        max=1.0,
        unit="",
        compiled="setup",
    )
    pause_s: float = _f(0.4, "mean length of such a pause (s)", min=0.0, unit="s", compiled="setup")
    miss_probability: float = _f(
        0.03,
        "chance a cue goes unnoticed (estimate: attentional lapses in sustained auditory "
        "tasks, a few per cent; 0-0.05 plausible)",
        min=0.0,
        max=1.0,
        unit="",
        compiled="setup",
    )
    cue_repeat_s: float = _f(
        0.5,
        "a token that lasts this long re-triggers the cue (s)",
        min=0.0,
        min_open=True,
        unit="s",
        compiled="read",
    )
    start_delay_s: float = _f(
        0.5, "time before the person starts moving (s)", min=0.0, unit="s", compiled="setup"
    )
    # The model's hypotheses: each a documented choice with its source; the defaults are the
    # paper's participant taken literally (every cue, pauses before the extreme, ex-Gaussian).
    cue_policy: str = _f(
        "every_cue",
        "how the person uses a cue, which carries no side: every_cue = reverse on every cue "
        "heard (the paper: the participant 'needed to rely completely on the feedback "
        "system'); refractory = ignore a cue within human.refractory_s of the start of one's "
        "own reversal (a cue then is taken to be about the wall just left; the psychological "
        "refractory period after a response lasts a few hundred ms, Welford 1952, Pashler "
        "1994); toward_cued_side = reverse only when the cue comes while moving toward the "
        "side one was moving toward at the previous cue heard (a cue right after a turn, "
        "heard moving away from the side last cued, is ignored; the first cue counts)",
        choices=CUE_POLICIES,
        unit="",
        compiled="setup",
    )
    refractory_s: float = _f(
        0.4,
        "refractory time from the start of one's reversal (s; estimate from the psychological "
        "refractory period, 0.3-0.5 s; Welford 1952, Pashler 1994). The reactive model's "
        "refractory cue policy ignores a cue within it; the internal model queues the "
        "response: a second reversal starts no sooner than this after the first (0 = no queue)",
        min=0.0,
        unit="s",
        compiled="setup",
    )
    anticipation: str = _f(
        "pause",
        "what the person does before the extreme they expect, timed from their previous leg "
        "(the paper: 'the pauses before the extreme that some of the motions exhibit'): pause "
        "= with human.pause_probability per leg, stop for an exponential human.pause_s at "
        "0.5-0.9 of the previous leg's duration; slow = with the same probability and timing, "
        "slow to human.slow_fraction of the held speed until the reversal; none = neither",
        choices=ANTICIPATIONS,
        unit="",
        compiled="setup",
    )
    slow_fraction: float = _f(
        0.5,
        "speed kept when slowing before an expected extreme, as a fraction of the held speed "
        "(dimensionless; estimate, the paper shows no speeds)",
        min=0.0,
        min_open=True,
        max=1.0,
        unit="",
        compiled="setup",
    )
    reaction_distribution: str = _f(
        "ex_gaussian",
        "reaction time from cue onset to the start of the reversal: ex_gaussian = normal "
        "plus exponential with human.reaction_time_s, reaction_sd_s, reaction_tau_s (the "
        "usual fit of simple reaction times, Hohle 1965, Luce 1986); fixed = always "
        "human.reaction_time_s (a contrast: no reaction-time spread)",
        choices=RT_DISTRIBUTIONS,
        unit="",
        compiled="setup",
    )
    # The internal model (pavsig_sim/operators/internal.py; docs/physics.md, "The person").
    # Each part is one key, with its unit, source and the range the robustness study may use.
    model: str = _f(
        "internal",
        "which person: internal = an internal model of the sweep (dead reckoning with scalar "
        "timing noise, attribution of each cue to a wall, a refractory period that queues a "
        "second response, intermittent corrections, a saturating stick, anticipation near the "
        "expected wall time; pavsig_sim/operators/internal.py); reactive = reverse on the cues "
        "by human.cue_policy, a speed drawn per leg (pavsig_sim/operators/human.py). The "
        "choice of default is argued in pavsig_bench/reproduce/claims.toml's change log",
        choices=HUMAN_MODELS,
        unit="",
        compiled="setup",
    )
    timing_cv: float = _f(
        0.15,
        "internal model: coefficient of variation of the person's sense of elapsed time, one "
        "clock rate drawn per leg so the sd grows in proportion to the interval (scalar "
        "timing, Weber's law for time: Gibbon 1977; human CVs 0.1-0.2, Rakitin et al. 1998, "
        "Wearden & Lejeune 2008); range 0.05-0.3",
        min=0.0,
        max=0.5,
        unit="",
        compiled="setup",
    )
    memory_legs: int = _f(
        4,
        "internal model: the expected sweep duration is the mean of the perceived durations "
        "of this many last legs (estimate: a short running memory of one's own intervals, as "
        "in scalar expectancy theory's reference memory; range 1-10)",
        min=1,
        max=50,
        unit="",
        compiled="setup",
    )
    attribution_fraction: float = _f(
        0.5,
        "internal model: a cue heard before this fraction of the expected sweep duration "
        "(perceived time since one's last turn) is attributed to the wall just left and is no "
        "reason to turn; later, to the wall ahead. 0.5 = the nearer wall of the dead-reckoned "
        "position (the half of the workspace being left); 0 = every cue is about the wall "
        "ahead. Range 0.3-0.7",
        min=0.0,
        max=1.0,
        unit="",
        compiled="setup",
    )
    correction_interval_s: float = _f(
        0.4,
        "internal model: the person corrects the stick (anticipation's pause or slowing and "
        "its end) only at instants this far apart, counted from the end of each reversal; a "
        "cue's reversal is event-triggered (intermittent control: Gawthrop, Loram, Lakie & "
        "Gollee 2011; Loram et al. 2011, open-loop intervals 0.3-0.5 s); 0 = every tick. "
        "Range 0.3-0.5 s",
        min=0.0,
        max=2.0,
        unit="s",
        compiled="setup",
    )
    stick: str = _f(
        "full",
        "internal model: full = the stick pushed to its round rim, at an angle off the "
        "horizontal drawn per leg (sd human.stick_angle_sd_deg), mapped as brachI/Oplexus does "
        "(linear from 1 speed unit at 4 % deflection to the joint's maximum speed, "
        "plant.shoulder_speed_cap_units, at full deflection, then capped; its Xbox profiles: "
        "smin 0.2, smax 5.0 of 5.0, wmin 1, shoulder wmax 67); drawn = a speed drawn per leg "
        "from N(human.speed_mean_units, human.speed_sd_units), as the reactive model",
        choices=STICKS,
        unit="",
        compiled="setup",
    )
    stick_angle_sd_deg: float = _f(
        8.0,
        "internal model, full stick: sd of the stick's angle off the horizontal along the rim, "
        "per leg (deg); the horizontal deflection is its cosine, so 8 deg costs about 1 % of "
        "the speed (estimate: a thumb pressing the stick sideways by feel; range 0-20 deg)",
        min=0.0,
        max=45.0,
        unit="deg",
        compiled="setup",
    )
    anticipation_fraction: float = _f(
        0.8,
        "internal model: the anticipation (human.anticipation, with human.pause_probability "
        "per leg) starts at the correction instant after which the perceived time since the "
        "last turn would pass this fraction of the expected sweep duration before the next "
        "instant (estimate: 'the pauses "
        "before the extreme that some of the motions exhibit', paper Results; range 0.6-0.95); "
        "a pause lasts at least an exponential human.pause_s, to the next correction instant",
        min=0.0,
        max=1.0,
        unit="",
        compiled="setup",
    )
