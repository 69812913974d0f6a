"""Mapped import of whitespace-separated ASCII and MAT files."""
import numpy as np
import pytest
from scipy.io import savemat

from sid.data.convert import ColumnMap, convert
from sid.errors import RecordError

MAP = """
[source]
format = "{fmt}"
skip_rows = {skip}
{matrix}
[columns]
t = {t}
alpha = {alpha}
q = {q}
[factors]
alpha = 0.017453292519943295
[aircraft]
name = "test"
mass = 1000.0
Ixx = 1000.0
Iyy = 2000.0
Izz = 3000.0
Ixz = 0.0
S = 10.0
b = 10.0
cbar = 1.0
[sidecar]
rho = 1.0
"""


def _map(tmp_path, fmt="ascii", skip=1, t=1, alpha=3, q=2, matrix=""):
    path = tmp_path / "map.toml"
    path.write_text(MAP.format(fmt=fmt, skip=skip, t=t, alpha=alpha, q=q, matrix=matrix))
    return ColumnMap.read(path)


def test_ascii_with_unit_factor(tmp_path):
    src = tmp_path / "data.asc"
    src.write_text("T Q ALFA_DEG\n" + "".join(f"  {0.1 * i:.1f}   {0.01 * i:.3f}   {5.0 + i:.2f}\n" for i in range(10)))
    rec = convert(src, _map(tmp_path))
    np.testing.assert_allclose(rec["alpha"], np.radians(5.0 + np.arange(10)))
    np.testing.assert_allclose(rec["q"], 0.01 * np.arange(10))
    assert rec.aircraft.mass == 1000.0 and rec.rho == 1.0
    rec.write(tmp_path / "out.csv")


def test_ascii_errors_name_line_and_column(tmp_path):
    src = tmp_path / "data.asc"
    src.write_text("header\n0.0 1.0 2.0\n0.1 x 2.0\n")
    with pytest.raises(RecordError, match="line 3: 'x' is not a number"):
        convert(src, _map(tmp_path))
    src.write_text("header\n0.0 1.0 2.0\n0.1 1.0\n")
    with pytest.raises(RecordError, match="line 3 has 2 columns"):
        convert(src, _map(tmp_path))
    src.write_text("header\n0.0 1.0 2.0\n0.1 1.0 2.0\n")
    with pytest.raises(RecordError, match="column of 'alpha' must be a number from 1 to 3"):
        convert(src, _map(tmp_path, alpha=7))


def test_degrees_left_unconverted_are_caught(tmp_path):
    src = tmp_path / "data.asc"
    src.write_text("".join(f"{0.1 * i:.1f} 0.0 {10.0 + i}\n" for i in range(5)))
    path = tmp_path / "nofactor.toml"
    path.write_text(MAP.format(fmt="ascii", skip=0, t=1, alpha=3, q=2, matrix="").replace("alpha = 0.017453292519943295", ""))
    with pytest.raises(RecordError, match="looks like deg.*converted with"):
        convert(src, ColumnMap.read(path))


def test_mat_matrix(tmp_path):
    data = np.column_stack([np.arange(5) * 0.5, np.zeros(5), np.full(5, 3.0)])
    savemat(tmp_path / "d.mat", {"data": data})
    rec = convert(tmp_path / "d.mat", _map(tmp_path, fmt="mat", matrix='matrix = "data"'))
    np.testing.assert_allclose(rec["alpha"], np.radians(3.0))
    assert rec.dt == 0.5
