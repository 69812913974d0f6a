"""Wall time of ``sidplan design examples/f16-lateral.toml`` on this machine, split by stage.

Runs the command as a user would (a fresh process), then prints the stages' times from its
plan.json. Target: under 60 s on the 2-core machine.

    .venv/bin/python benchmarks/design_time.py
"""
from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    sidplan = Path(sys.executable).with_name("sidplan")
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        subprocess.run([str(sidplan), "design", str(ROOT / "examples/f16-lateral.toml"), "--out", out], check=True,
                       stderr=subprocess.DEVNULL)
        wall = time.perf_counter() - start
        timings = json.loads((Path(out) / "timings.json").read_text())["timings_s"]
    print(f"sidplan design examples/f16-lateral.toml: {wall:.1f} s wall (target < 60 s)")
    for stage, seconds in timings.items():
        print(f"  {stage:<20} {seconds:6.1f} s")
    print(f"  {'start-up, reports':<20} {wall - sum(timings.values()):6.1f} s")


if __name__ == "__main__":
    main()
