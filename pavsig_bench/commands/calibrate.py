"""`pavsig calibrate TARGET --fit KEY --out FILE`: fit the simulator to a target run."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import typer

from pavsig_bench.commands.options import (
    OPT_ADDRESS,
    OPT_CONFIG,
    OPT_CONNECT_TIMEOUT,
    OPT_EXECUTOR,
    OPT_JOBS,
    OPT_JSON,
    OPT_QUIET,
    OPT_SET,
    OPT_WEIGHT,
    executor_for,
    number,
)
from pavsig_bench.errors import user_errors, warn
from pavsig_sim.core.config import load_config
from pavsig_sim.core.errors import ConfigError
from pavsig_sim.core.records import read_record


def _note(msg: str) -> None:
    print(msg, file=sys.stderr)


@user_errors
def calibrate(
    target: Path = typer.Argument(
        ..., metavar="TARGET", help="Target record (hardware, imported or simulated)."
    ),
    fit: list[str] = typer.Option(
        ...,
        "--fit",
        metavar="KEY",
        help="Configuration leaf to fit: a number, a flag or a choice (repeatable).",
    ),
    out: Path = typer.Option(
        ..., "--out", metavar="FILE", help="Fitted configuration TOML to write."
    ),
    trials_dir: Path | None = typer.Option(
        None,
        "--trials",
        metavar="DIR",
        help="Folder keeping every trial's score, so an interrupted calibration resumes "
        "(default: OUT with the suffix .trials).",
    ),
    range_: list[str] = typer.Option(
        [],
        "--range",
        metavar="KEY=LO:HI",
        help="Search range (default: a quarter to 4 times the start value, cut at the key's "
        "bounds; a range past a bound is refused). A choice key or a flag takes none: it is "
        "searched over all its values.",
    ),
    seeds: int = typer.Option(2, "--seeds", callback=number(1), help="Simulated seeds per point."),
    jobs: int | None = OPT_JOBS,
    executor: str = OPT_EXECUTOR,
    address: str | None = OPT_ADDRESS,
    connect_timeout_s: float = OPT_CONNECT_TIMEOUT,
    method: str = typer.Option(
        "tpe",
        "--method",
        metavar="tpe|cmaes|grid",
        help="Search: Optuna's TPE or CMA-ES (seeded from the run's seed), or the grid.",
    ),
    budget: int = typer.Option(
        60, "--budget", callback=number(1), help="Points to evaluate (tpe, cmaes)."
    ),
    batch: int = typer.Option(
        8, "--batch", callback=number(1), help="Points per sweep (tpe, cmaes): asked together."
    ),
    points: int = typer.Option(
        5, "--points", callback=number(2), help="Grid points per leaf in the first round (grid)."
    ),
    rounds: int = typer.Option(
        3, "--rounds", callback=number(1), help="Rounds of refinement, step halving (grid)."
    ),
    motions: int | None = typer.Option(
        None,
        "--motions",
        callback=number(1),
        help="Motions per simulated trial (default: the target's).",
    ),
    config: Path | None = OPT_CONFIG,
    set_: list[str] = OPT_SET,
    force: bool = typer.Option(
        False, "--force", help="Replace the --out file and start the --trials folder again."
    ),
    quiet: bool = OPT_QUIET,
    weight: list[str] = OPT_WEIGHT,
    json_: bool = OPT_JSON,
) -> None:
    """Fit configuration leaves to a target record.

    Simulated runs are matched to the target by the compare score."""
    from pavsig_bench import calibrate as cal
    from pavsig_bench.calibrate_search import METHODS
    from pavsig_bench.compare.distance import parse_weights
    from pavsig_bench.compare.legs import leg_table
    from pavsig_bench.compare.report import json_safe
    from pavsig_bench.outputs import check_apart, claim_file, clear_owned
    from pavsig_bench.sweep.effects import idle_keys

    if method not in METHODS:
        raise ConfigError("--method", " | ".join(METHODS), method)
    weights = parse_weights(weight)
    rec = read_record(target)
    base = cal.calibration_base(
        rec, target, fit, load_config(config) if config is not None else None, set_, motions
    )
    specs = cal.parse_specs(fit, range_, base)
    cal.check_target_legs(leg_table(rec), target)
    trials_dir = trials_dir if trials_dir is not None else out.with_suffix(".trials")
    claim_file(out, force=force, inputs=[target])
    check_apart(trials_dir, [target, out], option="--trials")
    if force:
        clear_owned(trials_dir, (f"{cal.ROUND_PREFIX}*",), force=True, what="pavsig calibrate",
                    option="--trials")  # fmt: skip
    for key in idle_keys(base, [{}], [s.key for s in specs]):
        warn(f"{key} has no effect: no simulated run of this target reads it")
    with executor_for(executor, jobs, address, connect_timeout_s, trials_dir) as pool:
        if not quiet:
            _note(
                f"calibrating {', '.join(s.key for s in specs)} against {target} by {method}: up "
                f"to {cal.planned_points(specs, method, budget, points, rounds)} points x {seeds} "
                "seeds, "
                f"{base.trial.motions} motions each (trial.max_time_s "
                f"{cal.trial_cap_s(rec, base):.0f} s, at most {cal.CAP_FACTOR:g}x the target's), "
                f"on {pool.description}; trials in {trials_dir}"
            )
        res = cal.calibrate(
            rec, base, specs, pool, trials_dir, seeds=seeds, method=method, budget=budget,
            batch=batch, points=points, rounds=rounds, weights=weights or None,
            progress=not quiet, note=None if quiet else _note,
        )  # fmt: skip
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(cal.fitted_toml(base, specs, res, target), encoding="utf-8")
    if json_:
        print(json.dumps(json_safe({**res.to_dict(), "out": str(out)}), sort_keys=True))
        return
    for s in specs:
        per = ", ".join(json.dumps(x) if s.categorical else f"{x:.4g}" for x in res.per_seed[s.key])
        print(f"{cal.spread_text(s, res)}; per seed: {per}")
    print(cal.interval_text(res))
    print(
        f"score {res.score_before:.3f} at the start -> {res.score_after:.3f} fitted; "
        f"{res.trials} simulated trials in {res.wall_time_s:.1f} s"
    )
    print(f"config: {out}")


def register(app: typer.Typer) -> None:
    app.command("calibrate")(calibrate)
