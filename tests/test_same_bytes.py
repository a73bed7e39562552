"""One seed gives one record whatever the CPU's kernels: the record-hash conditions, learned
look-ahead and a human condition under another BLAS kernel (``OPENBLAS_CORETYPE=Prescott``),
with numpy's SIMD dispatch cut to its baseline (``NPY_DISABLE_CPU_FEATURES``), and under the
defaults, each on the compiled and the Python loop, write the same ticks.csv and summary.json.

Each environment is one child process (the kernels are chosen when numpy loads) that runs
every condition on both loops; a trial is a few motions, so the whole test takes seconds.
docs/performance.md says which operations the trial path may use and why.
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MOTIONS = 4
SEED = 3

# name -> config leaves: the conditions of tests/golden/record_hashes.py (its `pavsig run`
# options as leaves), learned look-ahead, GTD with the human operator and with a trace cutoff
# (which GTD's renormalization applies), and two family kinds.
CONDITIONS: dict[str, dict[str, object]] = {
    "td0": {"learner.kind": "td", "learner.lam": 0.0},
    "td09": {"learner.kind": "td", "learner.lam": 0.9},
    "gtd": {"learner.kind": "gtd"},
    "la2": {"learner.kind": "td", "learner.lam": 0.9, "learner.lookahead": 2},
    "human-la2": {"operator.kind": "human", "learner.kind": "td", "learner.lookahead": 2},
    "human-la2-reactive": {
        "operator.kind": "human",
        "human.model": "reactive",
        "learner.kind": "td",
        "learner.lookahead": 2,
    },
    "learned": {"learner.lookahead_mode": "learned"},
    "human-gtd": {"operator.kind": "human", "learner.kind": "gtd"},
    "gtd-cutoff": {"learner.kind": "gtd", "learner.trace_cutoff": 0.05},
    # Family kinds (Python loop only): the lazy forms' running sums, rescaling and h's decay.
    "tdrc": {"learner.kind": "tdrc"},
    "htd-on-policy": {"learner.kind": "htd", "learner.target": "on_policy"},
}
#: Conditions only the Python loop implements.
PYTHON_ONLY = ("tdrc", "htd-on-policy")
LOOPS = ("auto", "python")
FILES = ("ticks.csv", "summary.json")

# The child: run every condition on both loops into OUT/<loop>/<name>; print each run's path.
CHILD = """
import json, sys
from pathlib import Path
from pavsig_sim.core.config import Config, with_values
from pavsig_sim.loop.run import simulate
spec = json.loads(sys.argv[1])
out, paths = Path(spec["out"]), {}
for name, leaves in spec["conditions"].items():
    cfg = with_values(Config(), {"trial.motions": spec["motions"], "seed": spec["seed"], **leaves})
    for loop in spec["loops"]:
        paths[f"{loop}/{name}"] = simulate(cfg, out / loop / name, loop=loop)["path"]
print(json.dumps(paths))
"""


def _numpy_dispatch_off() -> str:
    """NPY_DISABLE_CPU_FEATURES naming every SIMD target numpy dispatches to on this CPU
    beyond its baseline ("" when there is none)."""
    try:  # numpy 2; numpy 1.26 keeps the module under numpy.core
        from numpy._core import _multiarray_umath as umath
    except ImportError:
        from numpy.core import _multiarray_umath as umath
    return " ".join(f for f in umath.__cpu_dispatch__ if umath.__cpu_features__.get(f))


def _environments() -> dict[str, dict[str, str]]:
    base = {
        k: v
        for k, v in os.environ.items()
        if k not in ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES", "PAVSIG_LOOP")
    }
    envs = {"default": base, "prescott": {**base, "OPENBLAS_CORETYPE": "Prescott"}}
    off = _numpy_dispatch_off()
    if off:
        envs["numpy-baseline"] = {**base, "NPY_DISABLE_CPU_FEATURES": off}
    return envs


def _record_hash_conditions() -> list[str]:
    spec = importlib.util.spec_from_file_location(
        "record_hashes", ROOT / "tests" / "golden" / "record_hashes.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return list(module.CONDITIONS)


def test_conditions_cover_the_record_hash_conditions() -> None:
    """Every condition whose hash is committed is also run under the swapped kernels."""
    assert set(_record_hash_conditions()) <= set(CONDITIONS)


@pytest.fixture(scope="module")
def records(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Every environment's records, and the loop each run took."""
    root = tmp_path_factory.mktemp("same_bytes")
    outs: dict[str, Path] = {}
    for env_name, env in _environments().items():
        spec = {"out": str(root / env_name), "conditions": CONDITIONS, "loops": LOOPS}
        spec.update(motions=MOTIONS, seed=SEED)
        done = subprocess.run(
            [sys.executable, "-c", CHILD, json.dumps(spec)],
            env=env,
            capture_output=True,
            text=True,
            check=False,
        )
        assert done.returncode == 0, f"{env_name}: {done.stderr[-2000:]}"
        paths = json.loads(done.stdout.splitlines()[-1])
        (root / env_name / "paths.json").write_text(json.dumps(paths))
        outs[env_name] = root / env_name
    return outs


@pytest.mark.slow
def test_the_auto_loop_is_the_compiled_one_where_it_covers_the_run(
    records: dict[str, Path],
) -> None:
    """Both loops really ran: the auto runs took the compiled loop except for learned
    look-ahead and the family kinds, which only the Python loop implements."""
    from pavsig_sim.loop import fast

    if fast.unavailable() is not None:
        pytest.skip(f"no compiled loop here: {fast.unavailable()}")
    paths = json.loads((records["default"] / "paths.json").read_text())
    for name in CONDITIONS:
        assert paths[f"python/{name}"] == "python"
        python_only = name in PYTHON_ONLY
        assert paths[f"auto/{name}"] == ("python" if python_only else "compiled"), name


@pytest.mark.parametrize("name", list(CONDITIONS))
@pytest.mark.slow
def test_records_are_identical_across_kernels_and_loops(
    records: dict[str, Path], name: str
) -> None:
    """ticks.csv and summary.json of `name` are the same bytes in every environment and loop."""
    want = {f: (records["default"] / "python" / name / f).read_bytes() for f in FILES}
    assert want["ticks.csv"].count(b"\n") > 100
    for env_name, folder in records.items():
        for loop in LOOPS:
            for f in FILES:
                got = (folder / loop / name / f).read_bytes()
                assert got == want[f], f"{name}: {f} differs under {env_name}, {loop} loop"
