"""How long the commands a new user runs first take, end to end as a separate process each.

``sidplan --help``; ``sidplan identify`` on two 600-sample records, the lateral baseline maneuver
flown on the table aircraft at 60 Hz and the real HFB-320 flight record (at the path given;
skipped, and said so, when none is given),
with and without its report; ``sidplan report`` rendering that report again (HTML and PDF); and
the report's two renderings alone, each timed inside a fresh process from the same
``report.json``, so that their share of ``sidplan report`` shows. Prints wall time and the CPU
time of the process and its children beside the targets (help 0.5 s, identify 1.5 s, report
3 s), and the load average, since the machine may be shared: wall time on a busy machine is not
the commands'. Each row gives the best and the median wall time of its runs and the load average
when they ended; ``sidplan report`` is run five times rather than three, since on a shared machine
its best of three could be a quiet moment's and its median a burst's.

    .venv/bin/python benchmarks/cli_speed.py [PATH/TO/hfb320_1_10.asc]   # the HFB-320 record, where you keep it
"""
from __future__ import annotations

import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SIDPLAN = str(Path(sys.executable).with_name("sidplan"))
TARGETS = {"help": 0.5, "identify": 1.5, "report": 3.0}
RENDER = """import sys, time
import reports
report = reports.read_report(sys.argv[1])
start = time.process_time()
reports.render_{0}(report)
print(time.process_time() - start)
"""


def run(args: list[str], program: str = SIDPLAN) -> tuple[float, float, str]:
    """Wall and CPU (user + system, children included) seconds of ``program ARGS``, and its output."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run([program, *args], check=True, capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), done.stdout


def records(folder: Path, hfb320: Path | None) -> dict[str, tuple[Path, Path]]:
    """The 600-sample records and their models, by name."""
    table = folder / "table.csv"
    subprocess.run([SIDPLAN, "simulate", "--aircraft", "table", "--alpha-deg", "10", "--rate", "60", "--maneuver",
                    str(ROOT / "examples/lateral-baseline.toml"), "--out", str(table)], check=True, capture_output=True)
    found = {"table aircraft, lateral": (table, ROOT / "examples/models/lateral.toml")}
    if hfb320 is not None:
        flight = folder / "hfb320.csv"
        subprocess.run([SIDPLAN, "convert", str(hfb320), "--map", str(ROOT / "examples/hfb320-map.toml"),
                        "--out", str(flight)], check=True, capture_output=True)
        found["HFB-320 flight"] = (flight, ROOT / "examples/models/hfb320-longitudinal.toml")
    return found


def show(name: str, times: list[tuple[float, float, str]], target: float | None) -> None:
    walls = [t[0] for t in times]
    wall, cpu = min(walls), min(t[1] for t in times)
    print(f"{name:<48} {wall:7.2f} {statistics.median(walls):7.2f} {cpu:7.2f} {'' if target is None else target:>9}"
          f" {os.getloadavg()[0]:5.1f}")


def main(hfb320: Path | None) -> None:
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    if hfb320 is None:
        print("(no HFB-320 record given: its rows are skipped)")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        print(f"{'command (runs)':<48} {'wall s':>7} {'median':>7} {'CPU s':>7} {'target s':>9} {'load':>5}")
        show("help (3)", [run(["--help"]) for _ in range(3)], TARGETS["help"])
        report = folder / "report"
        for name, (path, model) in records(folder, hfb320).items():
            show(f"identify ({name}) (3)", [run(["identify", str(path), "--model", str(model), "--json",
                                                 str(folder / "out.json")]) for _ in range(3)], TARGETS["identify"])
            show(f"identify --report ({name}) (1)", [run(["identify", str(path), "--model", str(model), "--report",
                                                          str(report)])], None)
        # the last record's report: the flight record's when there is one
        show("report (HTML and PDF) (5)", [run(["report", str(report)]) for _ in range(5)], TARGETS["report"])
        for rendering in ("html", "pdf"):
            cpu = [float(run(["-c", RENDER.format(rendering), str(report / "report.json")], sys.executable)[2])
                   for _ in range(3)]
            print(f"{'  render_' + rendering + ' alone (CPU in process) (3)':<48} {'':>7} {'':>7} {min(cpu):7.2f}")
    print(f"load average after: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    given = Path(sys.argv[1]) if len(sys.argv) > 1 else None
    if given is not None and not given.is_file():
        sys.exit(f"cli_speed: no HFB-320 record at {given}")
    main(given)
