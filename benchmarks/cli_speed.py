"""How long the commands a new user runs first take, end to end as a separate process each.

``sidplan --help``; ``sidplan identify`` on a 600-sample record (the real HFB-320 flight record when
its path is given, else the lateral baseline maneuver flown on the table aircraft at 60 Hz), with
and without its report; and ``sidplan report`` rendering that report again (HTML and PDF). Prints
wall time and the CPU time of the process and its children beside the targets (help 0.5 s,
identify 1.5 s, report 3 s), and the load average, since the machine may be shared: wall time
on a busy machine is not the commands'.

    .venv/bin/python benchmarks/cli_speed.py [PATH/TO/hfb320_1_10.asc]
"""
from __future__ import annotations

import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SIDPLAN = str(Path(sys.executable).with_name("sidplan"))
TARGETS = {"help": 0.5, "identify": 1.5, "identify --report": None, "report": 3.0}


def run(args: list[str]) -> tuple[float, float]:
    """Wall and CPU (user + system, children included) seconds of ``sidplan ARGS``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run([SIDPLAN, *args], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def record(folder: Path, hfb320: str | None) -> tuple[Path, Path]:
    """A 600-sample record and its model."""
    out = folder / "run.csv"
    if hfb320:
        subprocess.run([SIDPLAN, "convert", hfb320, "--map", str(ROOT / "examples/hfb320-map.toml"), "--out", str(out)],
                       check=True, stdout=subprocess.DEVNULL)
        return out, ROOT / "examples/models/hfb320-longitudinal.toml"
    subprocess.run([SIDPLAN, "simulate", "--aircraft", "table", "--alpha-deg", "10", "--rate", "60", "--maneuver",
                    str(ROOT / "examples/lateral-baseline.toml"), "--out", str(out)], check=True, stdout=subprocess.DEVNULL)
    return out, ROOT / "examples/models/lateral.toml"


def main(hfb320: str | None) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        path, model = record(folder, hfb320)
        runs = {
            "help": ["--help"],
            "identify": ["identify", str(path), "--model", str(model), "--json", str(folder / "out.json")],
            "identify --report": ["identify", str(path), "--model", str(model), "--report", str(folder / "report")],
            "report": ["report", str(folder / "report")],
        }
        print(f"record: {'HFB-320 flight' if hfb320 else 'table aircraft, lateral baseline'} ({path.name}); "
              f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
        print(f"{'command':<18} {'wall s':>7} {'CPU s':>7} {'target s':>9}")
        for name, args in runs.items():
            times = [run(args) for _ in range(3)]
            wall, cpu = min(t[0] for t in times), min(t[1] for t in times)
            target = TARGETS[name]
            print(f"{name:<18} {wall:7.2f} {cpu:7.2f} {'' if target is None else f'{target:9.1f}'}")
        print(f"load average after: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
