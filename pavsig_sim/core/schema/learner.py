"""The learner's section: the GVF learner and the look-ahead."""

from __future__ import annotations

from dataclasses import dataclass

from pavsig_sim.core.schema.leaf import _f

#: How the look-ahead is set (``learner.lookahead_mode``; see :mod:`pavsig_sim.loop.lookahead`).
LOOKAHEAD_MODES = ("fixed", "learned")


@dataclass(frozen=True)
class LearnerConfig:
    """The GVF learner (paper Algorithms S1, S2)."""

    kind: str = _f(
        "td",
        "td = TD(lambda), gtd = GTD(lambda) with one GVF per direction (the paper's two, on "
        "the compiled loop); the family kinds offtd, gtdlambda, gtd2, htd, pgtd2, tdrc, etd, "
        "etdb, tb, vtrace, abtd, totd (pavsig_sim.learners.family; Python loop, with "
        "learner.target, alpha, eta, beta, zeta); gvf = the GVF learner learner.gvf names "
        "(a plug-in); or a registered kind",
        registry="learners",
        unit="",
        compiled="read",
        compiled_choices=("td", "gtd"),
    )
    lam: float = _f(
        0.9,
        "trace decay lambda (paper: 0 or 0.9 for TD, 0.9 for GTD)",
        min=0.0,
        max=1.0,
        unit="",
        compiled="read",
    )
    lookahead: int = _f(
        0,
        "look-ahead in shoulder-position bins (0 = off; paper: 1, 2, 4); fixed mode only",
        min=0,
        unit="bins",
        compiled="read",
    )
    gamma: float = _f(
        0.9,
        "discount per control tick (paper: 0.9)",
        min=0.0,
        max=1.0,
        max_open=True,
        unit="",
        compiled="read",
    )
    td_alpha: float = _f(
        0.1, "TD(lambda) step size (paper: 0.1)", min=0.0, min_open=True, unit="", compiled="read"
    )
    gtd_alpha: float = _f(
        0.2, "GTD(lambda) step size (paper: 0.2)", min=0.0, min_open=True, unit="", compiled="read"
    )
    gtd_beta: float = _f(
        0.01,
        "GTD(lambda) secondary step size beta (paper: 0.01)",
        min=0.0,
        unit="",
        compiled="read",
    )
    target: str = _f(
        "auto",
        "family kinds only (every kind but td and gtd): the GVF question the loop asks. "
        "directional = the paper's pair, one GVF per shoulder direction, rho = 1 for the one "
        "being moved and 0 for the other (paper, Algorithm S2); on_policy = one GVF, rho = 1 "
        "every tick (as its TD(lambda), Algorithm S1); auto = on_policy for the on-policy "
        "kind totd, directional for the off-policy kinds, whose question the paper's GTD asks",
        choices=("auto", "directional", "on_policy"),
        unit="",
        compiled="python",
    )
    alpha: float = _f(
        -1.0,
        "family kinds only: step size alpha of the primary weights; < 0 = the paper's for the "
        "target, 0.2 (its GTD(lambda)'s) directional and 0.1 (its TD(lambda)'s) on_policy, as "
        "those are the step sizes the paper chose for this representation (Algorithms S1, S2)",
        min=-1.0,
        unit="",
        compiled="python",
    )
    eta: float = _f(
        -1.0,
        "family kinds only: secondary step size as a multiple of alpha (gradient-TD kinds); "
        "< 0 = the kind's default: 0.05 for gtdlambda, gtd2, htd, pgtd2 (the paper's GTD "
        "beta / alpha = 0.01 / 0.2), 1 for tdrc (Ghiassian et al. 2020 fix alpha_h = alpha)",
        min=-1.0,
        unit="",
        compiled="python",
    )
    beta: float = _f(
        -1.0,
        "family kinds only: tdrc's regularisation of h (default 1, Ghiassian et al. 2020) or "
        "etdb's follow-on decay (default 0.5, estimate in [0, gamma]; Hallak et al. 2016); "
        "< 0 = the kind's default",
        min=-1.0,
        unit="",
        compiled="python",
    )
    zeta: float = _f(
        -1.0,
        "family kinds only: abtd's bootstrapping parameter in [0, 1] (Mahmood, Yu & Sutton "
        "2017); < 0 = its default 0.5 (Tree Backup with its largest uniform lambda)",
        min=-1.0,
        max=1.0,
        unit="",
        compiled="python",
    )
    gvf: str = _f(
        "",
        "learner.kind = gvf only: the GVF learner to run, named as pavsig study collision names "
        "one (a family kind, an entry point of the group pavsig.gvf_learners, or "
        "module:function building it as factory(n_features, **params)); asked learner.target's "
        "question (auto = directional) with learner.alpha, lam, eta, beta, zeta as it takes "
        "them (source: the family's protocol, pavsig_sim/learners/gvf.py)",
        unit="",
        compiled="python",
    )
    trace_cutoff: float = _f(
        0.0,
        "drop traces below this value (0 = exact algorithm; see learners docs for error)",
        min=0.0,
        max=1.0,
        max_open=True,
        unit="",
        compiled="read",
    )
    lookahead_mode: str = _f(
        "fixed",
        "fixed = read the contact prediction learner.lookahead bins ahead (the paper); "
        "learned = read it at the bin of the position the arm is predicted to reach before its "
        "partner can act on a token: position GVFs (Sherstan et al. 2015) predict the "
        "displacement, and the partner's latency is learned from the tokens and the reversals "
        "that follow (the paper's supplementary S3; pavsig_sim.loop.lookahead)",
        choices=LOOKAHEAD_MODES,
        unit="",
        compiled="read",
        compiled_choices=LOOKAHEAD_MODES,
    )
    position_horizon_s: float = _f(
        0.125,
        "learned mode: the first position-GVF horizon (s); each further one doubles it. A GVF "
        "of horizon tau has continuation 1 - dt/tau per control period, so at constant speed it "
        "predicts the displacement over the next tau seconds (Sherstan et al. 2015: one "
        "discount per time scale). This project's choice, with position_horizons: 0.125 to "
        "1 s spans a sequencer's milliseconds to a person's audio onset plus reaction time",
        min=0.0,
        min_open=True,
        max=10.0,
        unit="s",
        compiled="read",
    )
    position_horizons: int = _f(
        4,
        "learned mode: number of position-GVF horizons (doubling from position_horizon_s); "
        "the displacement at the horizon read is interpolated linearly between them, and in "
        "proportion below the first and past the last (exact at constant speed)",
        min=1,
        max=8,
        unit="",
        compiled="read",
    )
    position_alpha: float = _f(
        0.1,
        "learned mode: position-GVF step size (TD(lambda)'s, paper: 0.1)",
        min=0.0,
        min_open=True,
        unit="",
        compiled="read",
    )
    position_lam: float = _f(
        0.9,
        "learned mode: position-GVF trace decay lambda (as the paper's TD(0.9))",
        min=0.0,
        min_open=True,
        max=1.0,
        unit="",
        compiled="read",
    )
    position_on_policy: bool = _f(
        False,
        "learned mode: learn the position GVFs on every tick, the reversals that tokens cause "
        "and the pauses included (on-policy, as Sherstan et al. 2015 learned theirs); false = "
        "their target policy is the partner carrying on as it moves (no learning while it may "
        "be reacting to a token or while the arm slows): see pavsig_sim.loop.lookahead. An "
        "ablation",
        unit="",
        compiled="read",
    )
    position_trust: float = _f(
        2.0,
        "learned mode: a position GVF of horizon tau is read in a state only once that "
        "state's tiles have had this many times tau of learning (s/s); longer horizons are "
        "extrapolated, in proportion, from the longest that has. A TD prediction of horizon "
        "tau takes about tau of experience in a tile to settle (true online TD(lambda), "
        "self-loop), and a partner acting on frequent tokens gives little of it; 0 = read "
        "every horizon from the start",
        min=0.0,
        unit="",
        compiled="read",
    )
    position_every_ticks: int = _f(
        4,
        "learned mode: the position GVFs learn every this many control ticks, from the "
        "displacement and the time since their last step (4 ticks = 16 ms, in which the "
        "shoulder moves at most 0.13 of a bin at its speed cap: far below the shortest "
        "horizon; 1 = every tick, at about twice the per-tick cost)",
        min=1,
        max=100,
        unit="",
        compiled="read",
    )
    latency_onset_fraction: float = _f(
        0.5,
        "learned mode: a reversal's slowdown is confirmed once the shoulder's speed toward "
        "the way it was going falls below this fraction of its cruising speed; its onset is "
        "extrapolated back through this and the 80 % crossing (this project's choice: half "
        "is 10 sd of the speed read noise at 40 units)",
        min=0.0,
        min_open=True,
        max=1.0,
        max_open=True,
        unit="",
        compiled="read",
    )
    latency_max_s: float = _f(
        1.5,
        "learned mode: the longest latency considered (s): a reversal is timed only from a "
        "token up to this long before it, and the position GVFs learn again this long after a "
        "token nobody acted on (a missed cue)",
        min=0.0,
        min_open=True,
        unit="s",
        compiled="read",
    )
    latency_quiet_s: float = _f(
        1.0,
        "learned mode: a reversal is timed from the first token since the last reversal only "
        "if no token was sent in this long before it (s): else the partner may still be "
        "acting on the earlier one (a cue heard late or repeated). 1 s covers the partners of "
        "the look-ahead study (up to 0.8 s of audio onset plus reaction time)",
        min=0.0,
        unit="s",
        compiled="read",
    )
    latency_window: int = _f(
        15,
        "learned mode: the latency and stopping distance are medians of the last this many "
        "timed reversals (15: about 7 motions), the latency's spread their median absolute "
        "deviation: robust to the odd sample that is no reaction to its token, and following "
        "a partner who changes",
        min=1,
        max=1000,
        unit="",
        compiled="read",
    )
    lookahead_beyond_bins: int = _f(
        1,
        "learned mode: read the contact prediction this many bins beyond the predicted "
        "position's bin. A prediction decays in the bins the arm visits (the paper's "
        "forgetting), and the arm does visit the bin where it is predicted to stop, so 1 reads "
        "the nearest bin it is predicted not to reach; 0 reads the predicted position's own "
        "bin (S3 to the letter; see docs/learned_lookahead.md for what that does)",
        min=0,
        max=8,
        unit="bins",
        compiled="read",
    )
    latency_margin_sd: float = _f(
        2.0,
        "learned mode: the horizon read is the learned latency plus this many of its "
        "standard deviations (s/s), so the slower reactions are covered too (2: about 98 % "
        "of a normal spread; 0 = the mean reaction only)",
        min=0.0,
        unit="",
        compiled="read",
    )
