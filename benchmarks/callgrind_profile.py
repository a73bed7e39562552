"""Where a trial's instructions go, per simulated second, counted by callgrind (load-free).

Wall-clock shares on a shared machine move with whatever else runs; instruction counts do
not. This runs `pavsig run` under ``valgrind --tool=callgrind`` for a 2-motion and a 6-motion
trial (default config, records written) and reports, per simulated second of the difference
(so start-up and imports cancel out):

- ``total``: every instruction of the process;
- ``physics``: inclusive in Chipmunk's ``cpSpaceStep`` (the compact contact force included);
- ``rows``: inclusive in formatting record rows (the compiled ``rows_csv``, or the Python
  ``ROW_FORMAT %`` list comprehension, which callgrind cannot name: it falls in ``other``);
- ``other``: the rest (the tick's C, the Python it calls, the interpreter);
- ``physics_share``: physics / total, the instruction-count counterpart of bench's
  ``trial_physics_share``.

Run: ``python benchmarks/callgrind_profile.py [--tree PATH] [--set key=value ...]`` (needs
the Debian package ``valgrind``; about a minute per tree). ``--tree`` runs another checkout's
code (PYTHONPATH), e.g. the pure-Python main branch; ``PAVSIG_LOOP=python`` in the
environment profiles the Python loop of this tree.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

PATTERNS = {"physics": r"cpSpaceStep\.c:cpSpaceStep ", "rows": r"rows\.c:rows_csv "}


def profile(tree: Path | None, motions: int, extra: list[str]) -> tuple[dict[str, int], float]:
    """(instructions by part, simulated seconds) of one trial under callgrind."""
    env = dict(os.environ)
    if tree is not None:
        env["PYTHONPATH"] = str(tree)
    with tempfile.TemporaryDirectory() as tmp:
        out = f"{tmp}/callgrind.out"
        cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable]
        cmd += ["-m", "pavsig_bench", "run", "--out", f"{tmp}/r", "--json", "--quiet"]
        cmd += ["--motions", str(motions), *extra]
        # cwd=tmp: `python -m` puts the working directory first on sys.path (see ab_trial.py).
        done = subprocess.run(cmd, env=env, cwd=tmp, capture_output=True, text=True, check=False)
        if done.returncode != 0:
            raise SystemExit(done.stderr.strip()[-800:])
        sim_s = float(json.loads(done.stdout.splitlines()[-1])["sim_time_s"])
        parts = inclusive(out, PATTERNS)
    return parts, sim_s


def inclusive(out: str, patterns: dict[str, str]) -> dict[str, int]:
    """Instructions of the callgrind output `out` in all (``total``) and inclusive in the
    function each of `patterns` matches (name -> regex on callgrind_annotate's line)."""
    ann = subprocess.run(
        ["callgrind_annotate", "--inclusive=yes", "--threshold=100", out],
        capture_output=True, text=True, check=True,
    ).stdout  # fmt: skip
    total = re.search(r"([\d,]+) \S* *PROGRAM TOTALS", ann)
    assert total is not None, ann[:500]
    parts = {"total": int(total.group(1).replace(",", ""))}
    for name, pattern in patterns.items():
        lines = re.finditer(rf"^\s*([\d,]+) .*{pattern}", ann, re.M)
        parts[name] = max((int(m.group(1).replace(",", "")) for m in lines), default=0)
    return parts


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tree", type=Path, help="run this checkout's code (PYTHONPATH)")
    ap.add_argument("--set", dest="sets", action="append", default=[], help="config override")
    args = ap.parse_args()
    extra = [x for s in args.sets for x in ("--set", s)]
    (p2, t2), (p6, t6) = profile(args.tree, 2, extra), profile(args.tree, 6, extra)
    per_s = {k: (p6[k] - p2[k]) / (t6 - t2) for k in p2}
    per_s["other"] = per_s["total"] - per_s["physics"] - per_s["rows"]
    per_s["physics_share"] = per_s["physics"] / per_s["total"]
    print(json.dumps({"instructions_per_sim_s": per_s, "sim_s": [t2, t6]}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
