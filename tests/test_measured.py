"""Measured-data format: round trip, units, missing channels, and errors naming file, column and row."""
import numpy as np
import pytest

from fwmav_swarm.diagnose import measured
from fwmav_swarm.diagnose.measured import MeasuredData, MeasuredDataError


def _write(tmp_path, header, rows, meta="experiment: {kind: bench}\nvehicle: baseline\n"):
    (tmp_path / "run.csv").write_text(header + "\n" + "\n".join(rows) + "\n")
    (tmp_path / "run.yaml").write_text(meta)
    return tmp_path / "run.csv"


def test_round_trip(tmp_path):
    t = np.arange(5) * 0.002
    cols = {"time": t, "drive_vpp_left": np.full(5, 2.0), "drive_freq_left": np.full(5, 23.0),
            "current_left": np.array([0.1, 0.2, np.nan, 0.4, 0.5]), "force_z": np.linspace(0, 1e-2, 5)}
    p = measured.write(MeasuredData(cols, "bench", "baseline", {"source": "test"}), tmp_path)
    d = measured.read(tmp_path)
    assert p == tmp_path / "data.csv" and d.kind == "bench" and d.vehicle == "baseline"
    assert d.channels == ["current_left", "force_z"]
    np.testing.assert_allclose(d.columns["force_z"], cols["force_z"])
    assert np.isnan(d.columns["current_left"][2])
    assert d.drive("left")["vb"][0] == 2.5 and d.drive("right") is None


def test_units_in_header_and_metadata(tmp_path):
    p = _write(tmp_path, "time [ms],drive_vpp_left [V],drive_freq_left [Hz],current_left,theta_left [deg]",
               ["0,2,23,100,90", "2,2,23,200,45"],
               "experiment: {kind: bench}\nvehicle: baseline\nunits: {current_left: mA}\n")
    d = measured.read(p)
    np.testing.assert_allclose(d.time, [0, 0.002])
    np.testing.assert_allclose(d.columns["current_left"], [0.1, 0.2])
    np.testing.assert_allclose(d.columns["theta_left"], [np.pi / 2, np.pi / 4])


@pytest.mark.parametrize("header,rows,meta,match", [
    ("time [s],drive_vpp_left [V],drive_freq_left [Hz],current_left [A]", ["0,2,23,0.1", "0.002,2,23,abc"], None,
     r"run.csv: data row 2, column 'current_left': 'abc' is not a number"),
    ("time [s],drive_vpp_left [V],drive_freq_left [Hz],torque [N*m]", ["0,2,23,0", "0.002,2,23,0"], None,
     r"header, column 4 \('torque \[N\*m\]'\): unknown column 'torque'"),
    ("time [s],drive_vpp_left [V],drive_freq_left [Hz]", ["0,2,23", "0,2,23"], None,
     r"data row 2, column 'time': time must increase"),
    ("time [s],drive_vpp_left [V],drive_freq_left [Hz],current_left [V]", ["0,2,23,0", "1,2,23,0"], None,
     r"unit 'V' does not fit 'current_left'"),
    ("time [s],drive_vpp_left [V],drive_freq_left [Hz],current_left", ["0,2,23,0", "1,2,23,0"], None,
     r"no unit for 'current_left'"),
    ("time [s],current_left [A]", ["0,0", "1,0"], None, r"no commanded drive"),
    ("time [s],drive_vpp_left [V],drive_freq_left [Hz]", ["0,2,23", "1,2"], None, r"data row 2: 2 cells"),
    ("time [s],drive_vpp_left [V],drive_freq_left [Hz]", ["0,2,23", "1,12,23"], None,
     r"data row 2, column 'drive_vpp_left': 12 outside"),
    ("time [s],drive_vpp_left [V],drive_freq_left [Hz]", ["0,2,23", "1,2,23"],
     "experiment: {kind: flight}\n", r"run.yaml: experiment.kind: expected one of"),
])
def test_errors_name_file_column_row(tmp_path, header, rows, meta, match):
    p = _write(tmp_path, header, rows, *( [meta] if meta else []))
    with pytest.raises(MeasuredDataError, match=match):
        measured.read(p)


def test_missing_metadata(tmp_path):
    (tmp_path / "x.csv").write_text("time [s],drive_vpp_left [V]\n0,1\n1,1\n")
    with pytest.raises(MeasuredDataError, match=r"x.yaml: metadata file not found"):
        measured.read(tmp_path / "x.csv")


def _cols():
    t = np.arange(5) * 0.002
    return {"time": t, "drive_vpp_left": np.full(5, 2.0), "drive_freq_left": np.full(5, 23.0),
            "current_left": np.array([0.1, 0.2, np.nan, 0.4, 0.5]), "force_z": np.linspace(0, 1e-2, 5)}


def test_parquet_round_trip_equals_csv(tmp_path):
    data = MeasuredData(_cols(), "bench", "baseline", {"source": "test"})
    p = measured.write(data, tmp_path / "pq", fmt="parquet")
    measured.write(data, tmp_path / "csv")
    a, b = measured.read(tmp_path / "pq"), measured.read(tmp_path / "csv")
    assert p.name == "data.parquet" and not (tmp_path / "pq" / "data.csv").exists()
    assert a.channels == b.channels == ["current_left", "force_z"]
    for c in a.columns:
        np.testing.assert_allclose(a.columns[c], b.columns[c], rtol=1e-8)
    assert np.isnan(a.columns["current_left"][2])
    # the .yaml and the .parquet path name the same data set
    assert measured.read(tmp_path / "pq" / "data.yaml").path == str(p)


def test_parquet_units_from_names_field_metadata_and_yaml(tmp_path):
    pa = pytest.importorskip("pyarrow")
    import pyarrow.parquet as pq
    fields = [pa.field("time [ms]", pa.float64()), pa.field("drive_vpp_left", pa.float64(), metadata={"unit": "V"}),
              pa.field("drive_freq_left [Hz]", pa.int64()), pa.field("current_left", pa.float64())]
    tab = pa.Table.from_arrays([pa.array([0.0, 2.0]), pa.array([2.0, 2.0]), pa.array([23, 23]),
                                pa.array([100.0, None])], schema=pa.schema(fields))
    pq.write_table(tab, tmp_path / "run.parquet")
    (tmp_path / "run.yaml").write_text("experiment: {kind: bench}\nvehicle: baseline\nunits: {current_left: mA}\n")
    d = measured.read(tmp_path / "run.parquet")
    np.testing.assert_allclose(d.time, [0, 0.002])
    np.testing.assert_allclose(d.columns["drive_freq_left"], [23, 23])
    assert d.columns["current_left"][0] == pytest.approx(0.1) and np.isnan(d.columns["current_left"][1])


@pytest.mark.parametrize("arrays,names,match", [
    ([[0.0, 1.0], [2.0, 2.0], ["a", "b"]], ["time [s]", "drive_vpp_left [V]", "drive_freq_left [Hz]"],
     r"run.parquet: column 'drive_freq_left': type string is not numeric"),
    ([[0.0, 1.0], [2.0, None], [23.0, 23.0]], ["time [s]", "drive_vpp_left [V]", "drive_freq_left [Hz]"],
     r"run.parquet: data row 2, column 'drive_vpp_left': empty is not a finite number"),
    ([[0.0, 1.0], [2.0, 2.0], [23.0, 23.0]], ["time [s]", "drive_vpp_left [V]", "drive_freq_left"],
     r"run.parquet: header, column 3 \('drive_freq_left'\): no unit"),
])
def test_parquet_errors_name_file_column_row(tmp_path, arrays, names, match):
    pa = pytest.importorskip("pyarrow")
    import pyarrow.parquet as pq
    pq.write_table(pa.table({n: a for n, a in zip(names, arrays)}), tmp_path / "run.parquet")
    (tmp_path / "run.yaml").write_text("experiment: {kind: bench}\nvehicle: baseline\n")
    with pytest.raises(MeasuredDataError, match=match):
        measured.read(tmp_path / "run.parquet")


def test_not_parquet_and_two_tables(tmp_path):
    (tmp_path / "run.parquet").write_bytes(b"not parquet at all")
    (tmp_path / "run.yaml").write_text("experiment: {kind: bench}\nvehicle: baseline\n")
    with pytest.raises(MeasuredDataError, match=r"run.parquet: not a readable Parquet file"):
        measured.read(tmp_path / "run.parquet")
    (tmp_path / "run.csv").write_text("time [s],drive_vpp_left [V],drive_freq_left [Hz]\n0,2,23\n1,2,23\n")
    with pytest.raises(MeasuredDataError, match=r"both run.csv and run.parquet"):
        measured.read(tmp_path / "run.yaml")
    assert measured.read(tmp_path / "run.csv").time.size == 2  # naming the table itself is fine
