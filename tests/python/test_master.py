"""The railcosim master against fmpy and fmpy's SSP reader.

* `simulate` equals `fmpy.simulate_fmu` bit for bit (same step, same inputs, output_interval = step)
  on Stepper.fmu, and on TrainLTD.fmu when it has been packed;
* `run` on master/systems/stepper_chain.ssd: zero lag under Gauss-Seidel, one step under Jacobi;
  the loose .ssd and the same system packed as .ssp give identical files;
* fmpy.ssp.ssd.read_ssd (schema-validating) reads the test system;
* broken FMUs (fmi2Error, a panicking model, a wrong GUID) give the named error, not a crash.
"""
import csv
import json
import pathlib
import re
import shutil
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.util import read_csv

ROOT = pathlib.Path(__file__).resolve().parents[2]
SYSTEM = ROOT / "master" / "systems" / "stepper_chain.ssd"


@pytest.fixture(scope="session")
def stepper(fmu_test_dir):
    p = fmu_test_dir / "Stepper.fmu"
    if not p.is_file():
        pytest.skip(f"{p} not packed")
    return p


@pytest.fixture(scope="session")
def master(railcosim):
    if not railcosim.is_file():
        pytest.skip(f"{railcosim} not built")
    return railcosim


def run_master(master, *args, check=True):
    r = subprocess.run([str(master), "--no-progress", *map(str, args)], capture_output=True, text=True, timeout=600)
    if check and r.returncode != 0:
        raise AssertionError(f"railcosim {' '.join(map(str, args))} failed:\n{r.stderr}")
    return r


def read_master_csv(path):
    """Header names and float columns of a CSV written by the master."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    data = np.array([[float(c) for c in r] for r in rows[1:]])
    return header, data


def assert_bitwise_equal(header, data, result):
    for i, name in enumerate(header):
        ours = data[:, i]
        theirs = np.asarray(result[name], dtype=float)
        assert ours.shape == theirs.shape, f"{name}: {ours.shape} rows vs fmpy's {theirs.shape}"
        # Bit for bit: compare the IEEE-754 bit patterns (NaN-safe, signed zeros distinct).
        diff = np.nonzero(ours.view(np.int64) != theirs.view(np.int64))[0]
        assert diff.size == 0, f"{name}: first difference at row {diff[0]}: {ours[diff[0]]!r} vs fmpy {theirs[diff[0]]!r}"


def test_simulate_equals_fmpy_bit_for_bit_on_stepper(master, stepper, tmp_path):
    # A ramp-and-sine input sampled irregularly, so interpolation weights are not trivial.
    t = np.array([0.0, 0.13, 0.4, 0.77, 1.1, 1.5, 2.0])
    u = np.sin(3 * t) + t
    inp = tmp_path / "input.csv"
    with open(inp, "w") as f:
        f.write("time,u\n")
        for a, b in zip(t, u):
            f.write(f"{float(a)!r},{float(b)!r}\n")
    out = tmp_path / "master.csv"
    # Every output but the Stepper's own `time` (fmpy's result cannot hold two `time` fields).
    outputs = ["x", "y", "steps", "x_positive"]
    run_master(master, "simulate", stepper, "--stop", 2, "--step", 0.01, "--input", inp,
               "--start", "k=1.7", "--start", "x0=0.25", "--outputs", ",".join(outputs), "--out", out)
    header, data = read_master_csv(out)
    assert header == ["time"] + outputs
    assert data.shape[0] == 201, "a row at t = 0 and one per step"
    result = simulate_fmu(str(stepper), stop_time=2.0, output_interval=0.01, input=read_csv(str(inp)),
                          start_values={"k": 1.7, "x0": 0.25}, output=outputs)
    assert_bitwise_equal(header, data, result)


def write_input(path, rows):
    with open(path, "w") as f:
        f.write("time,u,enabled\n")
        for t, u, e in rows:
            f.write(f"{t!r},{u!r},{e}\n")


def both_runs(master, stepper, tmp_path, rows):
    inp = tmp_path / "input.csv"
    write_input(inp, rows)
    out = tmp_path / "master.csv"
    outputs = ["x", "y", "steps"]
    run_master(master, "simulate", stepper, "--stop", 1, "--step", 0.01, "--input", inp,
               "--start", "k=2", "--outputs", ",".join(outputs), "--out", out)
    header, data = read_master_csv(out)
    signals = np.array(rows, dtype=[("time", np.double), ("u", np.double), ("enabled", np.bool_)])
    result = simulate_fmu(str(stepper), stop_time=1.0, output_interval=0.01, input=signals,
                          start_values={"k": 2.0}, output=outputs)
    return header, data, result


def test_input_step_and_discrete_column_equal_fmpy_bit_for_bit(master, stepper, tmp_path):
    # The README's claim, on the two cases it names: a repeated time (a step in u at 0.25 s: the
    # value after it applies from 0.25 s on) and a discrete column (enabled, a Boolean input,
    # held), with the events on the communication grid.
    rows = [(0.0, 0.0, 1), (0.25, 1.0, 1), (0.25, 3.0, 1), (0.5, 2.0, 0), (0.75, 2.5, 1), (1.0, -1.0, 1)]
    header, data, result = both_runs(master, stepper, tmp_path, rows)
    assert_bitwise_equal(header, data, result)
    t, y, x = data[:, 0], data[:, header.index("y")], data[:, header.index("x")]
    # y = u set for the step that ends at the row: 3.0 for the step from the repeated time 0.25.
    assert y[np.argmin(abs(t - 0.26))] == 3.0
    # x frozen while enabled is false: the steps from 0.5 to 0.75.
    frozen = (t >= 0.5) & (t <= 0.75)
    assert np.all(x[frozen] == x[np.argmin(abs(t - 0.5))]) and x[np.argmin(abs(t - 0.76))] != x[frozen][0]


def test_an_input_event_off_the_grid_is_where_fmpy_and_railcosim_differ(master, stepper, tmp_path):
    # fmpy inserts a communication point at an input event between two grid points when the FMU
    # can handle a variable step (Stepper can); railcosim keeps its fixed grid and applies the new
    # value from the first grid point after the event (README: "Input tables"). Identical up to
    # the event.
    rows = [(0.0, 0.0, 1), (0.5, 2.0, 0), (0.755, 2.5, 1), (1.0, -1.0, 1)]
    header, data, result = both_runs(master, stepper, tmp_path, rows)
    assert 0.755 in result["time"] and 0.755 not in data[:, 0]
    before = data[:, 0] <= 0.75
    for i, name in enumerate(header):
        theirs = np.asarray(result[name], dtype=float)[: before.sum()]
        assert np.array_equal(data[before, i].view(np.int64), theirs.view(np.int64)), name


def test_simulate_equals_fmpy_bit_for_bit_on_train_ltd(master, fmu_dir, tmp_path):
    fmu = fmu_dir / "TrainLTD.fmu"
    if not fmu.is_file():
        pytest.skip(f"{fmu} not packed")
    out = tmp_path / "master.csv"
    # Every output (the master's default columns), 0.3 s at the seed's 1 ms step.
    run_master(master, "simulate", fmu, "--stop", 0.3, "--step", 0.001, "--out", out)
    header, data = read_master_csv(out)
    assert len(header) > 700 and "group.front.force" in header and "vehicle[120].v" in header
    result = simulate_fmu(str(fmu), stop_time=0.3, output_interval=0.001, output=header[1:])
    assert_bitwise_equal(header, data, result)


def system_copy(tmp_path, stepper):
    """The committed system with its sources pointing at the packed Stepper.fmu under test."""
    text = SYSTEM.read_text().replace("../../target/fmu-test/Stepper.fmu", str(stepper))
    p = tmp_path / "stepper_chain.ssd"
    p.write_text(text)
    return p


def pack_ssp(tmp_path, stepper):
    ssp = tmp_path / "stepper_chain.ssp"
    with zipfile.ZipFile(ssp, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", SYSTEM.read_text().replace("../../target/fmu-test/Stepper.fmu", "resources/Stepper.fmu"))
        z.write(stepper, "resources/Stepper.fmu")
    return ssp


def test_chain_lag_gauss_seidel_zero_jacobi_one_step(master, stepper, tmp_path):
    ssd = system_copy(tmp_path, stepper)
    cols = {}
    for order in ("gauss-seidel", "jacobi"):
        out = tmp_path / order
        run_master(master, "run", ssd, "--stop", 1, "--step", 0.05, "--order", order, "--output-interval", 0.05, "--out", out)
        header, data = read_master_csv(out / "results.csv")
        cols[order] = {n: data[:, i] for i, n in enumerate(header)}
        summary = json.loads((out / "summary.json").read_text())
        assert summary["steps"] == 20 and summary["step"] == 0.05 and summary["strategy"] == "stepper_chain"
        assert summary["bodies"] is None and summary["dofs"] is None and summary["peak_yq"] is None
    gs, jac = cols["gauss-seidel"], cols["jacobi"]
    # A.x decays from x0 = 1 with k = 2 (exact per step): check against exp(-2 t) (round-off only).
    assert np.max(np.abs(gs["A.x"] - np.exp(-2 * gs["time"]))) < 1e-14
    assert np.array_equal(gs["B.y"], gs["A.x"]), "Gauss-Seidel: zero lag"
    assert jac["B.y"][0] == jac["A.x"][0], "initialization propagated A.x(0) to B.u"
    assert np.array_equal(jac["B.y"][1:], jac["A.x"][:-1]), "Jacobi: one step lag"
    assert np.array_equal(gs["B.u"], gs["B.y"]), "connected inputs are written"


def test_loose_ssd_and_ssp_give_identical_results(master, stepper, tmp_path):
    ssd = system_copy(tmp_path, stepper)
    ssp = pack_ssp(tmp_path, stepper)
    for name, system in (("ssd", ssd), ("ssp", ssp)):
        run_master(master, "run", system, "--stop", 1, "--step", 0.01, "--out", tmp_path / name)
    assert (tmp_path / "ssd" / "results.csv").read_bytes() == (tmp_path / "ssp" / "results.csv").read_bytes()


def test_fmpy_schema_validating_reader_reads_our_system(stepper, tmp_path):
    from fmpy.ssp.ssd import read_ssd
    ssd = read_ssd(str(pack_ssp(tmp_path, stepper)), validate=True)
    assert ssd.name == "stepper_chain"
    names = [c.name for c in ssd.system.elements]
    assert names == ["A", "B"]
    (conn,) = ssd.system.connections
    assert (conn.startElement, conn.startConnector, conn.endElement, conn.endConnector) == ("A", "x", "B", "u")
    a = ssd.system.elements[0]
    params = {p.name: (p.type, p.value) for b in a.parameterBindings for s in b.parameterValues for p in s.parameters}
    assert params["k"] == ("Real", "2") and params["mode"] == ("Enumeration", "decay")


def test_loose_ssd_validates_against_the_ssp_schema():
    from lxml import etree
    from fmpy.ssp.ssd import validate_tree
    validate_tree(etree.parse(str(SYSTEM)).getroot(), "SystemStructureDescription.xsd")


def test_fmi2_error_is_named(master, stepper, tmp_path):
    r = run_master(master, "simulate", stepper, "--stop", 1, "--step", 0.1, "--start", "fail_at=0.5",
                   "--out", tmp_path / "o.csv", check=False)
    assert r.returncode == 1, r.stderr
    assert "panicked" not in r.stderr
    assert re.search(r'FMU "Stepper" \(Stepper\.fmu\): fmi2DoStep returned fmi2Error at t = 0\.4 s', r.stderr), r.stderr
    assert "[Stepper]" in r.stderr, "the FMU's own log line is shown with the instance name"


def test_panicking_model_is_a_named_error(master, stepper, tmp_path):
    r = run_master(master, "simulate", stepper, "--stop", 1, "--step", 0.1, "--start", "panic_at=0.3",
                   "--out", tmp_path / "o.csv", check=False)
    assert r.returncode == 1, r.stderr
    assert "fmi2DoStep returned fmi2Error at t = 0.2" in r.stderr, r.stderr


def test_wrong_guid_is_named(master, stepper, tmp_path):
    bad = tmp_path / "Stepper.fmu"
    with zipfile.ZipFile(stepper) as src, zipfile.ZipFile(bad, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = re.sub(rb'guid="[^"]*"', b'guid="{00000000-0000-0000-0000-000000000000}"', data)
            dst.writestr(item, data)
    r = run_master(master, "simulate", bad, "--stop", 1, "--step", 0.1, "--out", tmp_path / "o.csv", check=False)
    assert r.returncode == 1 and "panicked" not in r.stderr, r.stderr
    assert "fmi2Instantiate returned NULL" in r.stderr and "{00000000-0000-0000-0000-000000000000}" in r.stderr, r.stderr


def test_info_lists_variables(master, stepper):
    r = run_master(master, "info", stepper)
    assert "model name       Stepper" in r.stdout
    assert "Enumeration Mode {decay=1, hold=2}" in r.stdout, r.stdout
    for name in ("k", "x0", "u", "x", "y", "fail_at", "panic_at", "steps", "mode", "label", "enabled", "log_message", "time", "x_positive"):
        assert re.search(rf"^\s+\d+\s+{re.escape(name)}\s", r.stdout, re.M), name


def test_fmu_log_is_routed_with_the_instance_name(master, stepper, tmp_path):
    ssd = system_copy(tmp_path, stepper)
    r = run_master(master, "--debug-logging", "run", ssd, "--stop", 0.2, "--step", 0.1,
                   "--start", "B.log_message=hello from B", "--out", tmp_path / "o")
    lines = r.stderr.splitlines()
    assert lines.count("[B] info: hello from B") == 2, "logged under logEvents at each of the 2 steps"
    assert not any(l.startswith("[A]") and "hello" in l for l in lines), "A has no message"


def test_strategy_d_system_validates_against_the_ssp_schema():
    from lxml import etree
    from fmpy.ssp.ssd import validate_tree
    validate_tree(etree.parse(str(ROOT / "master" / "systems" / "strategy_d.ssd")).getroot(), "SystemStructureDescription.xsd")
