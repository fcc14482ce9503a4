"""Measurement CSVs (aspifmu.csvio): units in the header, sniffed delimiters, refusals
that name the likely unit error."""
import warnings

import numpy as np
import pytest
from aspifmu.csvio import read_measurements, uniform_sample_time, write_measurements

T = np.array([0.0, 0.001, 0.002, 0.003])
V = np.array([0.0, 1.5, -2.25, 3.0])
X = np.array([0.5, 2.0, -1.0, 4.5])


def _write(tmp_path, text, name="data.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _rows(scale_t, scale_v, scale_x):
    return "".join(",".join(_fmt(val, ".") for val in (t * scale_t, v * scale_v, x * scale_x))
                   + "\n" for t, v, x in zip(T, V, X, strict=False))


def _fmt(val, decimal):
    return repr(float(val)).replace(".", decimal)


@pytest.mark.parametrize("header, scales", [
    ("time,v,x", (1, 1, 1)),
    ("Time,V,X", (1, 1, 1)),
    ("TIME [s],v [A],x [um]", (1, 1, 1)),
    ("time [ms],v [mA],x [nm]", (1e3, 1e3, 1e3)),
    ("time (ms),v (A),x (m)", (1e3, 1, 1e-6)),
    ("time [s], v [A] , X [µm]", (1, 1, 1)),
])
def test_units_and_case_are_converted_to_s_A_um(tmp_path, header, scales):
    path = _write(tmp_path, header + "\n" + _rows(*scales))
    data = read_measurements(path)
    np.testing.assert_allclose(data.time, T, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(data.v, V, rtol=1e-12)
    np.testing.assert_allclose(data.x, X, rtol=1e-12)


@pytest.mark.parametrize("delim, decimal", [(",", "."), (";", "."), ("\t", "."), (";", ","),
                                            ("\t", ",")])
def test_delimiter_is_sniffed(tmp_path, delim, decimal):
    header = delim.join(["other", "x [um]", "v [A]", "time [s]"])
    body = "".join(delim.join(["7", _fmt(x, decimal), _fmt(v, decimal), _fmt(t, decimal)]) + "\n"
                   for t, v, x in zip(T, V, X, strict=False))
    data = read_measurements(_write(tmp_path, header + "\n" + body))
    np.testing.assert_array_equal(data.x, X)
    np.testing.assert_array_equal(data.v, V)
    np.testing.assert_array_equal(data.time, T)


def test_x_in_metres_without_unit_is_refused_naming_the_unit(tmp_path):
    path = _write(tmp_path, "time,v,x\n" + _rows(1, 1, 1e-6))
    with pytest.raises(ValueError, match=r"column 'x'.*implausible.*in m.*'x \[m\]'"):
        read_measurements(path)


def test_x_in_nm_without_unit_is_refused(tmp_path):
    path = _write(tmp_path, "time,v,x\n" + _rows(1, 1, 1e4))
    with pytest.raises(ValueError, match=r"'x \[nm\]'"):
        read_measurements(path)


def test_v_in_mA_without_unit_is_refused(tmp_path):
    path = _write(tmp_path, "time,v,x\n" + _rows(1, 1e3, 1))
    with pytest.raises(ValueError, match=r"column 'v'.*'v \[mA\]'"):
        read_measurements(path)


def test_time_in_ms_without_unit_warns(tmp_path):
    path = _write(tmp_path, "time,v,x\n" + _rows(1e3, 1, 1))
    with pytest.warns(UserWarning, match=r"'time \[ms\]'"):
        read_measurements(path)


def test_implausible_scale_with_a_unit_only_warns(tmp_path):
    path = _write(tmp_path, "time,v,x [m]\n" + _rows(1, 1, 1e-12))
    with pytest.warns(UserWarning, match="check the unit"):
        read_measurements(path)


def test_plausible_data_raise_no_warning(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        read_measurements(_write(tmp_path, "time,v,x\n" + _rows(1, 1, 1)))


@pytest.mark.parametrize("text, match", [
    ("", "empty file"),
    ("time,v,y\n0,1,2\n", "no column 'x'"),
    ("time,v,x,X\n0,1,2,3\n", "'x' appears twice"),
    ("time,v,x [furlong]\n0,1,2\n", r"unit \[furlong\] is not known"),
    ("time,v,x\n", "no data rows"),
    ("time,v,x\n0,1\n", "line 2: 2 fields"),
    ("time,v,x\n0,1,abc\n", "line 2: not a number"),
    ("time,v,x\n0,1,nan\n", "column 'x' is not finite"),
])
def test_bad_files_are_refused_with_a_message(tmp_path, text, match):
    with pytest.raises(ValueError, match=match):
        read_measurements(_write(tmp_path, text))


def test_write_then_read_round_trips(tmp_path):
    path = tmp_path / "m.csv"
    write_measurements(path, T, V, X, fmt="%.17g")
    assert path.read_text().splitlines()[0] == "time [s],v [A],x [um]"
    data = read_measurements(path)
    np.testing.assert_array_equal(np.column_stack([data.time, data.v, data.x]),
                                  np.column_stack([T, V, X]))


def test_uniform_sample_time():
    assert uniform_sample_time(T) == pytest.approx(1e-3, rel=1e-12)
    with pytest.raises(ValueError, match="not uniformly sampled"):
        uniform_sample_time([0.0, 1.0, 3.0])
    with pytest.raises(ValueError, match="must increase"):
        uniform_sample_time([0.0, 0.0])


def test_lab_headers_are_read_by_name_with_their_units(tmp_path):
    """A lab's own header: the columns named by --time-col/--v-col/--x-col (with or
    without the bracketed unit, any case), the header's units still applied."""
    text = "Time [ms];Current [A];Displacement [mm]\n" + "".join(
        f"{_fmt(t * 1e3, ',')};{_fmt(v, ',')};{_fmt(x * 1e-3, ',')}\n" for t, v, x in zip(T, V, X, strict=False))
    path = _write(tmp_path, text)
    for names in (("Time", "current", "DISPLACEMENT"),
                  ("time [ms]", "Current [A]", "Displacement [mm]")):
        data = read_measurements(path, time_col=names[0], v_col=names[1], x_col=names[2])
        np.testing.assert_allclose(data.time, T)
        np.testing.assert_allclose(data.v, V)
        np.testing.assert_allclose(data.x, X)
    with pytest.raises(ValueError, match=r"no column 'Displacement \[um\]' \(for x\)"):
        read_measurements(path, v_col="Current", x_col="Displacement [um]")


def test_a_header_of_other_names_is_refused_naming_the_options(tmp_path):
    path = _write(tmp_path, "Time [ms];Current [A];Displacement [um]\n0;1;2\n")
    with pytest.raises(ValueError) as err:
        read_measurements(path)
    for part in ("Time [ms], Current [A], Displacement [um]", "--time-col", "--v-col",
                 "--x-col"):
        assert part in str(err.value)


def test_quasi_static_data_need_no_time_column(tmp_path):
    path = _write(tmp_path, "Current [mA];Displacement [um]\n" + "".join(
        f"{_fmt(v * 1e3, ',')};{_fmt(x, ',')}\n" for v, x in zip(V, X, strict=False)))
    with pytest.raises(ValueError, match="no column 'time'"):
        read_measurements(path, v_col="Current", x_col="Displacement")
    data = read_measurements(path, v_col="Current", x_col="Displacement", require_time=False)
    assert data.time is None and len(data) == V.size
    np.testing.assert_allclose(data.v, V)
    with pytest.raises(ValueError, match="no column 'Time'"):
        read_measurements(path, time_col="Time", v_col="Current", x_col="Displacement",
                          require_time=False)


def test_a_delimiter_ending_each_line_is_read(tmp_path):
    path = _write(tmp_path, "Current [A];Displacement [um];\n0,5;1,25;\n1;2;\n")
    data = read_measurements(path, v_col="Current", x_col="Displacement", require_time=False)
    np.testing.assert_allclose(data.v, [0.5, 1.0])
    np.testing.assert_allclose(data.x, [1.25, 2.0])
