"""Run the examples and the manual's commands; write what they print to docs/_generated/.

The manual shows output only from these runs (``--8<-- "NAME.txt"``, pymdownx.snippets),
never typed by hand, so a figure on a page is the one this checkout prints.
``scripts/docs.sh`` runs this before ``mkdocs build``; docs/_generated/ is not committed.

Each command runs in a scratch folder in which ``urdf/``, ``examples/`` and ``scripts/``
are the checkout's, so the commands read as typed at the repository's root and their
output files (``-o``, ``--plots``) land in the scratch, not in the checkout.

Usage: ``python scripts/docs_outputs.py [NAME …]`` (default: every run).
"""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "_generated"
B24 = "urdf/boom_24m_3r.urdf"
SLAB_24 = "x,y,z\n15,-3,8\n15,3,8\n11,3,4\n"
SLAB_MINE = "x,y,z\n18,-3,6\n18,3,6\n14,3,3\n"


@dataclass
class Run:
    """One page's output: steps, each a ``boomkit`` command, ``python SCRIPT`` or ``cat FILE``."""

    name: str
    steps: list[str]
    files: dict[str, str] = field(default_factory=dict)  # written into the scratch first
    status: int = 0  # the exit status the last step must have
    figures: str = ""  # a folder of the scratch whose PNGs are kept as NAME-*.png
    bare: bool = False  # only the last step's output (a markdown table for the page itself)


RUNS = [
    Run("tutorial-make-urdf", ["boomkit make-urdf examples/my_boom.toml -o my_boom.urdf"]),
    Run("tutorial-info", ["boomkit info my_boom.urdf"]),
    Run("tutorial-pose", ["boomkit pose my_boom.urdf --q 0 30 -60 -30 --line-mass 29.5"]),
    Run(
        "tutorial-study",
        [
            "boomkit study my_boom.urdf --random 10000 --seed 1 --line-mass 29.5"
            " --method exact paper -o study.csv --plots figures"
        ],
        figures="figures",
    ),
    Run("tutorial-worst", ["boomkit worst my_boom.urdf --of deviation --line-mass 29.5"]),
    Run("tutorial-reach", ["boomkit reach my_boom.urdf --target 18 3 6 --line-mass 29.5"]),
    Run(
        "tutorial-path",
        [
            "cat slab.csv",
            "boomkit path my_boom.urdf --waypoints slab.csv --line-mass 29.5 -o trajectory.csv",
        ],
        files={"slab.csv": SLAB_MINE},
    ),
    Run("demo", ["python scripts/demo.py"]),
    Run("reach-24m", [f"boomkit reach {B24} --target 15 2 8 --line-mass 29.5"]),
    Run("reach-out-of-reach", [f"boomkit reach {B24} --target 40 0 8"], status=2),
    Run(
        "path-24m",
        [
            "cat slab.csv",
            f"boomkit path {B24} --waypoints slab.csv --line-mass 29.5 -o trajectory.csv",
        ],
        files={"slab.csv": SLAB_24},
    ),
    Run(
        "study-24m-summary",
        [
            f"boomkit study {B24} --random 10000 --seed 1 --line-mass 29.5 --method exact paper"
            " -o study.csv --json-summary"
        ],
    ),
    Run("spec-change", ["python scripts/spec_change.py"], bare=True),
    Run("pose-36m", ["boomkit pose urdf/boom_36m_4r.urdf --q 0 45 -10 -10 -10 --line-mass 29.5"]),
    Run("worst-24m", [f"boomkit worst {B24}"]),
    Run("worst-torque-json", [f"boomkit worst {B24} --of torque:j1 --payload 200 --json"]),
    Run("worst-utilisation", [f"boomkit worst {B24} --of utilisation:boom1"], status=2),
    Run(
        "worst-utilisation-36m",
        ["boomkit worst urdf/boom_36m_4r.urdf --of utilisation:boom1 --line-mass 29.5"],
    ),
    Run(
        "sweep-36m",
        [
            "boomkit sweep urdf/specs/boom_36m_4r.toml --vary section.1.box.height=0.9:1.3:0.1"
            " --vary section.2.box.flange=0.010:0.016:0.002 --random 2000 --max-utilisation 0.12"
            " -o designs.csv --plots figures"
        ],
        figures="figures",
    ),
    Run(
        "calibrate-inclinometers",
        [
            f"boomkit study {B24} --grid 'j1=10:80:35,j2=-150:-30:60,j3=-49|35' --sensors"
            " --noise-deg 0.01 --method none -o readings.csv",
            f"boomkit calibrate {B24} readings.csv --inclinometers -o calibrated.urdf",
        ],
    ),
]

#: The runnable examples: each ``examples/NAME.py`` prints NAME.txt.
EXAMPLES = sorted(p.stem for p in (ROOT / "examples").glob("*.py"))
#: Arguments of an example's run for the manual: the control loop's 1,000 cycles (its
#: default 10,000, scripts/bench.py's figure, would take minutes of every build).
EXAMPLE_ARGS = {"control_loop": ["--steps", "1000"]}


def _env() -> dict[str, str]:
    """This checkout's boomkit first on the path; no progress bars, no colour."""
    env = dict(
        os.environ,
        PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])),
    )
    env.pop("BOOMKIT_ANNOUNCE_START", None)
    return env


def _step(scratch: Path, step: str) -> tuple[int, str]:
    """Run one step in the scratch; its exit status and what it printed (both streams)."""
    argv = shlex.split(step)
    if argv[0] == "cat":
        return 0, (scratch / argv[1]).read_text(encoding="utf-8")
    if argv[0] == "python":
        argv = [sys.executable, *argv[1:]]
    else:
        argv = [sys.executable, "-m", "boomkit.cli", *argv[1:]]
    done = subprocess.run(
        argv, cwd=scratch, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        text=True, timeout=300, check=False,
    )  # fmt: skip
    return done.returncode, done.stdout


def run_command(run: Run, scratch: Path) -> str:
    """One :class:`Run`'s text: each step as ``$ step`` and its output."""
    for name, text in run.files.items():
        (scratch / name).write_text(text, encoding="utf-8")
    lines = []
    for k, step in enumerate(run.steps):
        status, text = _step(scratch, step)
        want = run.status if k == len(run.steps) - 1 else 0
        if status != want:
            raise SystemExit(f"docs_outputs: '{step}' exited {status}, not {want}:\n{text}")
        lines += [text.rstrip("\n")] if run.bare else [f"$ {step}", text.rstrip("\n")]
    if run.figures:
        for png in sorted((scratch / run.figures).glob("*.png")):
            shutil.copyfile(png, OUT / f"{run.name}-{png.name}")
        shutil.rmtree(scratch / run.figures)  # the next run's figures are its own
    return "\n".join(lines) + "\n"


def run_example(name: str) -> str:
    """What ``python examples/NAME.py`` prints, run from the repository's root."""
    script = [sys.executable, str(ROOT / "examples" / f"{name}.py"), *EXAMPLE_ARGS.get(name, [])]
    done = subprocess.run(
        script, cwd=ROOT, env=_env(),
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300, check=False,
    )  # fmt: skip
    if done.returncode != 0:
        raise SystemExit(
            f"docs_outputs: examples/{name}.py exited {done.returncode}:\n{done.stdout}"
        )
    return done.stdout


def _timed(name: str, make: Callable[[], str]) -> str:
    """Write NAME.txt from ``make()``; a line saying how long it took."""
    start = time.perf_counter()
    (OUT / f"{name}.txt").write_text(make(), encoding="utf-8")
    return f"docs/_generated/{name}.txt in {time.perf_counter() - start:.1f} s"


def _group(runs: list[Run]) -> list[str]:
    """Run one group of commands in order, in a scratch of its own."""
    with tempfile.TemporaryDirectory(prefix="boomkit-docs-") as folder:
        scratch = Path(folder)
        for part in ("urdf", "examples", "scripts"):
            (scratch / part).symlink_to(ROOT / part, target_is_directory=True)
        return [_timed(run.name, lambda run=run: run_command(run, scratch)) for run in runs]


def main(names: list[str]) -> int:
    """Write every (or every named) run's output; say how long each took.

    The tutorial's commands build on each other (its URDF), so they run in order in one
    scratch; the other commands and the examples run beside them, one process each at a
    time, on two cores.
    """
    OUT.mkdir(parents=True, exist_ok=True)
    chosen = set(names)
    runs = [r for r in RUNS if not chosen or r.name in chosen]
    examples = [e for e in EXAMPLES if not chosen or e in chosen]
    tutorial = [r for r in runs if r.name.startswith("tutorial-")]
    others = [r for r in runs if not r.name.startswith("tutorial-")]

    def the_examples() -> list[str]:
        return [_timed(e, lambda e=e: run_example(e)) for e in examples]

    with ThreadPoolExecutor(max_workers=2) as pool:
        jobs = [pool.submit(_group, tutorial), pool.submit(_group, others)]
        jobs.append(pool.submit(the_examples))
        for job in jobs:
            print("\n".join(job.result()))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
