"""What one trial of the robustness study costs a worker, in CPU seconds or instructions.

    nice python benchmarks/robustness_trial_cost.py [--tasks 12] [--callgrind] [--tree PATH]

The tasks are every k-th trial of the study's slice that ``pavsig reproduce --robustness
--samples 2 --trials 1`` runs (953 trials: the one-at-a-time ranges and 2 Latin-hypercube
settings, 1 seed), so each protocol condition is among them. Each is run as a worker runs it:
the task pickled and unpickled (what the process pool does), then `run_task` (the trial, its
columns, its measures, its summary row). The first task runs once more before, as warm-up.

Without ``--callgrind``: CPU seconds of this process per task (time.process_time), the mean of
the tasks. With it: the same under ``valgrind --tool=callgrind``, twice (the warm-up alone,
then the warm-up and the tasks), and the difference per task, so imports and first calls
cancel: instructions in all (``total``), inclusive in Chipmunk's ``cpSpaceStep``
(``physics``) and in the compiled trial's ``trial_run`` (``trial``: the tick's C and the
Python it calls), and the rest (``outside``: building the arm and the trial, the columns,
the measures, the row). Instruction counts do not move with the machine's load; CPU seconds
do. ``--tree`` runs another checkout's code (PYTHONPATH), e.g. main's for "before".
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from callgrind_profile import inclusive  # this folder: the script's own, first on sys.path

PATTERNS = {"physics": r"cpSpaceStep\.c:cpSpaceStep ", "trial": r"trial\.c:trial_run "}


def tasks(n: int) -> list[object]:
    """`n` tasks spread evenly over the slice, and the warm-up task first."""
    from pavsig_bench.reproduce.claims import load
    from pavsig_bench.reproduce.robustness import robustness_sweep
    from pavsig_bench.sweep.plan import Task
    from pavsig_sim.core.config import Config

    sweep, _ = robustness_sweep(Config(), load(), False, 2, 1, 0)
    specs = list(sweep.trials())
    chosen = specs[:: max(1, len(specs) // max(n, 1))][:n]
    make = [Task(sweep.trial, sweep.base, s, None, sweep.trial_args, sweep.metrics) for s in chosen]
    return [Task(sweep.trial, sweep.base, specs[0], None, sweep.trial_args, sweep.metrics), *make]


def run(n: int) -> float:
    """Run the warm-up and `n` tasks here; CPU s per task (the warm-up left out)."""
    from pavsig_bench.sweep.plan import run_task

    warm, *rest = tasks(n)
    run_task(pickle.loads(pickle.dumps(warm)))
    t0 = time.process_time()
    for task in rest:
        row = run_task(pickle.loads(pickle.dumps(task)))
        assert row["status"] == "ok", row
    return (time.process_time() - t0) / max(n, 1)


def counted(tree: str | None, n: int) -> dict[str, int]:
    """Instructions by part of a run of `n` tasks (and the warm-up) under callgrind."""
    env = dict(os.environ)
    if tree is not None:
        env["PYTHONPATH"] = tree
    with tempfile.TemporaryDirectory() as tmp:
        out = f"{tmp}/callgrind.out"
        cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable]
        cmd += [str(Path(__file__).resolve()), "--tasks", str(n), "--inside"]
        # cwd=tmp: the script's own folder, not this checkout, comes first on sys.path.
        done = subprocess.run(cmd, env=env, cwd=tmp, capture_output=True, text=True, check=False)
        if done.returncode != 0:
            raise SystemExit(done.stderr.strip()[-800:])
        return inclusive(out, PATTERNS)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tasks", type=int, default=12)
    ap.add_argument("--callgrind", action="store_true")
    ap.add_argument("--tree", default=None)
    ap.add_argument("--inside", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.inside:
        run(args.tasks)
        return
    if not args.callgrind:
        if args.tree is not None:
            env = {**os.environ, "PYTHONPATH": args.tree}
            cmd = [sys.executable, str(Path(__file__).resolve()), "--tasks", str(args.tasks)]
            sys.exit(
                subprocess.run(cmd, env=env, cwd=tempfile.gettempdir(), check=False).returncode
            )
        cpu = run(args.tasks)
        load_1min = os.getloadavg()[0]
        print(json.dumps({"tasks": args.tasks, "cpu_s_per_task": round(cpu, 4), "load": load_1min}))
        return
    base, full = counted(args.tree, 0), counted(args.tree, args.tasks)
    per = {k: (full[k] - base[k]) / args.tasks for k in full}
    per["outside"] = per["total"] - per["trial"]
    out = {k: f"{v / 1e6:.1f} M" for k, v in per.items()}
    out["physics_share"] = f"{per['physics'] / per['total']:.3f}"
    print(json.dumps({"tasks": args.tasks, "per_task": out}))


if __name__ == "__main__":
    main()
