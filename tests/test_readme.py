"""The README's promises a new user acts on: its record table is the reader's, and its Python example runs."""
import re
from pathlib import Path

from sid.data.record import CHANNELS
from tests.known_truth import fly

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def _section(title: str) -> str:
    return README.split(f"## {title}\n", 1)[1].split("\n## ", 1)[0]


def test_the_record_table_names_every_channel_with_its_unit():
    rows = [line.split("|")[1:3] for line in _section("Flight records").splitlines() if line.startswith("| `")]
    units = {}
    for names, unit in rows:
        names, unit = re.findall(r"`(\w+)`", names), [u.strip() for u in unit.split(",")]
        for k, name in enumerate(names):
            units[name] = unit[k] if len(unit) == len(names) else unit[0]
    assert set(units) == set(CHANNELS)
    for name, unit in units.items():
        assert unit.replace("²", "^2").replace("³", "^3") == CHANNELS[name], name


def test_the_python_example_runs(tmp_path, monkeypatch, capsys):
    code = re.search(r"```python\n(.*?)```", _section("Python API"), re.S).group(1)
    for k, seed in enumerate((3, 4), 1):
        fly(seed=seed, duration=8.0, rate_hz=25.0).write(tmp_path / f"run{k}.csv")
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})
    shown = capsys.readouterr().out
    assert "converged" in shown and "Cl: beta" in shown
