"""A benchmark as a list of launcher runs over named axes (hands, seeds), resumable and timed.

Each step of a benchmark config (``conf/benchmark/*.yaml``) is one launcher call with Hydra overrides,
repeated over some of the benchmark's axes; a step may be a ``--multirun`` (its run dirs go below the
step's dir). The runner expands the axes in order (the first axis outermost, so a cut-short benchmark
has finished whole hands), runs each call as a subprocess of the same Python, and writes
``benchmark_step.json`` (command, rc, wall and CPU seconds) into the step's dir only after it
succeeded: a second run of the same benchmark skips what is done. A failed call is recorded in
``benchmark.json`` and the runner goes on with the next axis value; the command exits non-zero at the
end, naming every failed step.
"""

from __future__ import annotations

import itertools
import json
import resource
import shlex
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

from tensorsyn.runs import atomic_write_text

STEP_RECORD = "benchmark_step.json"
BENCHMARK_RECORD = "benchmark.json"
_REPO = Path(__file__).resolve().parents[1]  # holds launchers/, in a checkout and in site-packages


class BenchmarkFailed(RuntimeError):
    """Some steps of a benchmark failed; the message names each with its dir and exit status."""


@dataclass(frozen=True)
class Step:
    """One launcher call, repeated over ``over`` (names of the benchmark's axes).

    ``args`` are Hydra overrides formatted with the axis values and ``out`` (the benchmark's dir) and
    ``dir`` (this call's dir), e.g. ``hand={hand} seed={seed}``; ``multirun`` adds ``--multirun`` and
    ``hydra.sweep.dir={dir}``, otherwise ``hydra.run.dir={dir}`` is added. ``only`` restricts an axis for
    this step (``{seed: [0, 1]}``: a table that needs fewer seeds than the benchmark's axis)."""

    name: str
    launcher: str
    args: str
    over: Sequence[str] = ()
    multirun: bool = False
    only: Mapping[str, Sequence[Any]] = field(default_factory=dict)

    def calls(self, axes: Mapping[str, Sequence[Any]], fixed: Mapping[str, Any]) -> list[dict[str, Any]]:
        unknown = [a for a in self.over if a not in axes]
        if unknown:
            raise ValueError(f"benchmark step {self.name!r}: `over` names unknown axes {unknown} (have {list(axes)})")
        outside = [a for a in self.only if a not in self.over]
        if outside:
            raise ValueError(f"benchmark step {self.name!r}: `only` names axes {outside} that are not in `over` {list(self.over)}")
        if any(fixed[a] not in self.only[a] for a in self.only if a in fixed):
            return []
        free = [a for a in self.over if a not in fixed]
        return [{**{a: fixed[a] for a in self.over if a in fixed}, **dict(zip(free, values))}
                for values in itertools.product(*([v for v in axes[a] if a not in self.only or v in self.only[a]]
                                                  for a in free))]

    def directory(self, out: Path, values: Mapping[str, Any]) -> Path:
        parts = [f"{values['hand']}"] if "hand" in values else []
        parts.append(self.name)
        parts += [f"{a[0]}{values[a]}" for a in self.over if a != "hand"]
        return out.joinpath(*parts)

    def command(self, out: Path, values: Mapping[str, Any], extra: str = "") -> list[str]:
        """``extra``: overrides appended to the call (after ``args``, so they win), e.g. a smoke test's sizes."""
        directory = self.directory(out, values)
        try:
            args = shlex.split(self.args.format(out=out, dir=directory, **values))
        except KeyError as e:
            raise ValueError(f"benchmark step {self.name!r}: args use {{{e.args[0]}}}, which is neither an axis in "
                             f"`over` ({list(self.over)}) nor out/dir") from None
        launcher = _REPO / "launchers" / f"{self.launcher}.py"
        if not launcher.exists():
            raise ValueError(f"benchmark step {self.name!r}: no launcher {launcher}")
        mode = ["--multirun", f"hydra.sweep.dir={directory}"] if self.multirun else [f"hydra.run.dir={directory}"]
        return [sys.executable, str(launcher), *mode, *args, *shlex.split(extra)]


class Benchmark:
    """Steps over axes (``axes: {hand: [...], seed: [...]}``), run in axis order, step order inside;
    ``extra``: Hydra overrides added to every call (``benchmark.extra='train.iterations=2'``: a smoke run)."""

    def __init__(self, name: str, axes: Mapping[str, Sequence[Any]], steps: Mapping[str, Mapping[str, Any]],
                 extra: str = ""):
        if not axes:
            raise ValueError(f"benchmark {name!r}: no axes")
        self.name, self.extra = name, extra
        self.axes = {k: list(v) for k, v in axes.items()}
        self.steps = [Step(name=n, **dict(s)) for n, s in steps.items()]

    def plan(self, out: Path) -> list[tuple[Step, dict[str, Any], Path, list[str]]]:
        """Every call, in the order it runs: the outer axis (e.g. the hand) first, then the steps."""
        outer, *_ = self.axes
        calls = []
        for value in self.axes[outer]:
            for step in self.steps:
                fixed = {outer: value} if outer in step.over else {}
                if outer not in step.over and value != self.axes[outer][0]:
                    continue  # a step not over the outer axis runs once, with the first value
                for values in step.calls(self.axes, fixed):
                    calls.append((step, values, step.directory(out, values), step.command(out, values, self.extra)))
        return calls

    def run(self, out: str | Path, *, dry_run: bool = False) -> dict[str, Any]:
        """Run what is not done yet; return the record written to ``<out>/benchmark.json``."""
        out = Path(out)
        calls = self.plan(out)
        record: dict[str, Any] = {"benchmark": self.name, "axes": self.axes, "steps": []}
        failed = []
        for i, (step, values, directory, command) in enumerate(calls, 1):
            done = directory / STEP_RECORD
            label = f"[{i}/{len(calls)}] {step.name} " + " ".join(f"{k}={v}" for k, v in values.items())
            if done.exists():
                print(f"{label}: done ({done})", flush=True)
                record["steps"].append(json.loads(done.read_text()))
                continue
            print(f"{label}: {shlex.join(command)}", flush=True)
            if dry_run:
                continue
            directory.mkdir(parents=True, exist_ok=True)
            entry = {"step": step.name, "values": values, "dir": str(directory), "command": _shown(command),
                     **_timed(command, directory / "benchmark_step.log")}
            if entry["rc"] == 0:
                atomic_write_text(done, json.dumps(entry, indent=2))
                print(f"{label}: ok, {entry['wall_seconds']:.0f} s wall, {entry['cpu_seconds']:.0f} s CPU", flush=True)
            else:
                failed.append(f"{step.name} {values} (rc {entry['rc']}, log {directory / 'benchmark_step.log'})")
                print(f"{label}: FAILED rc={entry['rc']}, see {directory / 'benchmark_step.log'}", flush=True)
            record["steps"].append(entry)
        if not dry_run:
            out.mkdir(parents=True, exist_ok=True)
            atomic_write_text(out / BENCHMARK_RECORD, json.dumps(record, indent=2))
        if failed:
            raise BenchmarkFailed(f"benchmark {self.name!r} in {out}: {len(failed)} step(s) failed: " + "; ".join(failed))
        return record


def _shown(command: list[str]) -> str:
    """The call as a user types it (``python launchers/<name>.py ...``): the record and the pages that
    quote it do not carry this machine's interpreter and checkout paths."""
    return shlex.join(["python", f"launchers/{Path(command[1]).name}", *command[2:]])


def _timed(command: list[str], log: Path) -> dict[str, Any]:
    """Run ``command`` with its output in ``log``: rc, wall and CPU seconds (the child's, user + system)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    with open(log, "w") as f:
        rc = subprocess.run(command, stdout=f, stderr=subprocess.STDOUT).returncode  # relative paths: the caller's cwd
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return {"rc": rc, "wall_seconds": round(time.perf_counter() - start, 2),
            "cpu_seconds": round((after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), 2)}


def step_records(out: str | Path) -> list[dict[str, Any]]:
    """The finished steps below ``out`` (their ``benchmark_step.json``), for the reports' time tables."""
    return [json.loads(p.read_text()) for p in sorted(Path(out).rglob(STEP_RECORD))]
