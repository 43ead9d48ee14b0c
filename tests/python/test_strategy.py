"""`railcosim strategy a|b|c|d` on the packed FMUs (target/fmu).

* a and d write the same columns, named as the WagonGroup variables, at 0.01 s, and the summary
  schema of the design (strategy, force_direction, order for d, peak_yq per wagon and curve);
* strategy a through railcosim and through fmpy (`simulate_fmu` with the recorded boundary table
  as `input`, `output_interval` = the step) agree bit for bit: the table has a row at every
  communication point;
* b and c (rest_of_train = single_dof / big_masses: the rest of the train inside WagonGroup)
  write the same columns and summary schema as a and d, with the model sizes counted by the FMU
  (283 / 487 and 53 / 257), and over these first 2 s on tangent track b's boundary forces and
  wagon 120's speed follow a's (TrainLTD's forces driving the group) closely;
* the packer's target/fmu/strategy_d.ssp runs as the loose master/systems/strategy_d.ssd;
* over the first 35 s strategy d finds curve 1 for every wagon with its outer-wheel peak.
"""
import json
import pathlib

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.util import read_csv

from test_master import assert_bitwise_equal, read_master_csv, run_master

ROOT = pathlib.Path(__file__).resolve().parents[2]
STOP = 2.0
STEP = 0.001
WAGONS = [117, 118, 119, 120]


@pytest.fixture(scope="module")
def fmus(fmu_dir, railcosim):
    for f in ("TrainLTD.fmu", "WagonGroup.fmu"):
        assert (fmu_dir / f).is_file(), f"{fmu_dir / f} not packed (tools/test packs it first)"
    assert railcosim.is_file(), f"{railcosim} not built"
    return fmu_dir


def strategy(railcosim, fmu_dir, which, out, *extra, check=True):
    return run_master(railcosim, "strategy", which, "--stop", STOP, "--step", STEP, "--out", out,
                      "--fmu-dir", fmu_dir, *extra, check=check)


@pytest.fixture(scope="module")
def run_a(railcosim, fmus, tmp_path_factory):
    out = tmp_path_factory.mktemp("a")
    strategy(railcosim, fmus, "a", out)
    return out


@pytest.fixture(scope="module")
def run_d(railcosim, fmus, tmp_path_factory):
    out = tmp_path_factory.mktemp("d")
    strategy(railcosim, fmus, "d", out, "--force-direction", "coupler_line")
    return out


def expected_columns():
    cols = ["time", "front.s", "front.v", "rear.s", "rear.v"]
    cols += [f"wagon[{k}].s" for k in reversed(WAGONS)]
    cols += ["boundary.front.force", "boundary.rear.force"]
    cols += [f"coupler[{k}].force" for k in (117, 118, 119)]
    return cols


def test_strategy_a_writes_the_wagon_group_columns_at_10_ms(run_a):
    header, data = read_master_csv(run_a / "results.csv")
    # The families the task names, each complete: 32 wheels x (Y, Q, YQ2m), 4 leading wheelsets
    # x (y, yaw), 16 wheelsets' curvature.
    names = set(header)
    assert len(header) == len(names), "a column twice"
    for w in WAGONS:
        assert f"wagon[{w}].s" in names
        assert f"wagon[{w}].axle[1].y" in names and f"wagon[{w}].axle[1].yaw" in names
        assert f"wagon[{w}].axle[2].y" not in names, "only the leading wheelsets' y"
        for j in range(1, 5):
            assert f"wagon[{w}].axle[{j}].curvature" in names
            for side in ("left", "right"):
                for f in ("Y", "Q", "YQ2m"):
                    assert f"wagon[{w}].axle[{j}].{side}.{f}" in names
                assert f"wagon[{w}].axle[{j}].{side}.YQ" not in names
    assert len(header) == 1 + 4 + 4 + 2 + 3 + 32 * 3 + 4 * 2 + 16
    for c in expected_columns():
        assert c in names, c
    # 0.01 s = 10 steps: 201 rows over 2 s, the times exact multiples.
    assert data.shape[0] == 201
    assert np.array_equal(data[:, 0], np.arange(201) * 10 * STEP)
    # The wheels carry the wagon: every Q near 130 t g / 8 = 159 kN (10 % band: 2 s of running).
    q = data[:, [i for i, n in enumerate(header) if n.endswith(".Q")]]
    assert q.shape[1] == 32 and np.all(np.abs(q / (130e3 * 9.81 / 8) - 1) < 0.1)


def test_summary_schema(run_a, run_d):
    a = json.loads((run_a / "summary.json").read_text())
    d = json.loads((run_d / "summary.json").read_text())
    for s in (a, d):
        for key in ("step", "simulated_s", "init_s", "wall_s", "cpu_s", "rt_factor", "steps", "bodies", "dofs"):
            assert key in s, key
        assert s["step"] == STEP and s["steps"] == 2000 and s["simulated_s"] == STOP
        assert (s["bodies"], s["dofs"]) == (44, 248)
        # Every wagon, by curve; the first 2 s run on the straight (the first curve starts after
        # about 11 s), so no curve yet.
        assert sorted(s["peak_yq"]) == [f"wagon{w}" for w in WAGONS]
        assert all(v == {} for v in s["peak_yq"].values())
    assert (a["strategy"], a["force_direction"]) == ("a", "tangential") and "order" not in a
    assert (d["strategy"], d["force_direction"], d["order"]) == ("d", "coupler_line", "gauss-seidel")


def test_a_and_d_write_the_same_columns(run_a, run_d):
    ha, da = read_master_csv(run_a / "results.csv")
    hd, dd = read_master_csv(run_d / "results.csv")
    assert ha == hd and da.shape == dd.shape
    # The same scenario: the group starts at the same place and speed, and both move on.
    i = ha.index("front.s")
    assert da[0, i] == dd[0, i] and da[-1, i] > da[0, i] + 30


def test_strategy_a_equals_fmpy_bit_for_bit(run_a, fmus):
    header, data = read_master_csv(run_a / "results.csv")
    table = read_csv(str(run_a / "boundary_inputs.csv"))
    assert table.dtype.names == ("time", "front.force", "rear.force", "front.neighbour.s",
                                 "rear.neighbour.s", "front.neighbour.y", "rear.neighbour.y")
    assert len(table) == 2001, "a row at every communication point"
    result = simulate_fmu(str(fmus / "WagonGroup.fmu"), stop_time=STOP, output_interval=STEP,
                          input=table, output=header[1:])
    # railcosim writes every 10th communication point.
    assert_bitwise_equal(header, data, result[::10])


@pytest.fixture(scope="module")
def run_b(railcosim, fmus, tmp_path_factory):
    out = tmp_path_factory.mktemp("b")
    strategy(railcosim, fmus, "b", out)
    return out


@pytest.fixture(scope="module")
def run_c(railcosim, fmus, tmp_path_factory):
    out = tmp_path_factory.mktemp("c")
    strategy(railcosim, fmus, "c", out)
    return out


def test_b_and_c_write_the_columns_and_summary_of_a(run_a, run_b, run_c):
    ha, da = read_master_csv(run_a / "results.csv")
    for run, which, size in ((run_b, "b", (283, 487)), (run_c, "c", (53, 257))):
        h, d = read_master_csv(run / "results.csv")
        assert h == ha and d.shape == da.shape, which
        assert np.array_equal(d[:, 0], da[:, 0])
        s = json.loads((run / "summary.json").read_text())
        for key in ("step", "simulated_s", "init_s", "wall_s", "cpu_s", "rt_factor", "steps"):
            assert key in s, key
        assert (s["strategy"], s["force_direction"]) == (which, "tangential") and "order" not in s
        assert (s["bodies"], s["dofs"]) == size, which
        assert sorted(s["peak_yq"]) == [f"wagon{w}" for w in WAGONS]


def test_b_follows_a_on_tangent_track(run_a, run_b, run_c):
    # The same train: in b the boundary couplers are integrated with the rest of the train, in
    # a TrainLTD's forces drive the group one step late; over 2 s of tangent track in the
    # quasi-static start they differ by tens of N (0.5 % of the ~175 kN peak allowed) and
    # 1e-4 m/s. c lumps the train into 9 blocks: wagon 120's speed within 0.01 m/s of b's.
    ha, da = read_master_csv(run_a / "results.csv")
    _, db = read_master_csv(run_b / "results.csv")
    _, dc = read_master_csv(run_c / "results.csv")
    v = ha.index("front.v")
    assert np.max(np.abs(db[:, v] - da[:, v])) < 1e-4
    assert np.max(np.abs(dc[:, v] - db[:, v])) < 0.01
    for name in ("boundary.front.force", "boundary.rear.force"):
        i = ha.index(name)
        peak = np.max(np.abs(da[:, i]))
        assert peak > 1e5, name
        assert np.max(np.abs(db[:, i] - da[:, i])) < 0.005 * peak, name


def test_packed_strategy_d_ssp_runs_as_the_loose_ssd(railcosim, fmus, tmp_path):
    # The packer's archive (SystemStructure.ssd + resources/TrainLTD.fmu, WagonGroup.fmu) and the
    # loose master/systems/strategy_d.ssd (sources ../../target/fmu/*.fmu) are the same system.
    ssp = fmus / "strategy_d.ssp"
    assert ssp.is_file(), f"{ssp} not packed (cargo run --release -p tools -- package packs it)"
    loose = ROOT / "master" / "systems" / "strategy_d.ssd"
    outs = []
    for name, system in (("ssp", ssp), ("ssd", loose)):
        out = tmp_path / name
        run_master(railcosim, "run", system, "--stop", 0.05, "--step", STEP, "--out", out)
        outs.append((out / "results.csv").read_bytes())
    assert outs[0].count(b"\n") == 1 + 6, "header + rows at 0, 0.01, ..., 0.05 s"
    assert outs[0] == outs[1]


def test_strategy_d_finds_curve_1_and_its_peak_per_wagon(coupling_runs):
    # The first 35 s (the CI window of the validation plan): every wagon's leading wheelset runs
    # through curve 1 (R = 200 m, left-hand: curvature +0.005 1/m; wagon 120 from about 11 s to
    # 32 s). The summary's peak, taken at every 1 ms communication point, is at least the largest
    # right-wheel (outer) YQ2m of the 10 ms rows inside the window, and YQ2m changes only every
    # 0.5 m (27 ms at 18.5 m/s), so the rows see nearly every value: within 0.02 of it.
    # The run (`strategy d --stop 35`) is the shared one of coupling_runs.py.
    out = coupling_runs[("d_tan", 1e-3)]["dir"]
    summary = json.loads((out / "summary.json").read_text())
    header, data = read_master_csv(out / "results.csv")
    t = data[:, 0]
    for w in WAGONS:
        k = data[:, header.index(f"wagon[{w}].axle[1].curvature")]
        right = data[:, header.index(f"wagon[{w}].axle[1].right.YQ2m")]
        inside = k != 0
        assert np.all(k[inside] > 0), "curve 1 turns left"
        assert abs(k.max() - 1 / 200) < 1e-9
        entered, left = t[inside][0], t[inside][-1]
        assert 9 < entered < 13 and 30 < left < 35, (w, entered, left)
        peaks = summary["peak_yq"][f"wagon{w}"]
        assert list(peaks) == ["curve1"], peaks
        seen = right[inside].max()
        assert seen <= peaks["curve1"] <= seen + 0.02, (w, peaks, seen)
        # Flanging in a 200 m curve: clearly above the tangent's level, below the 0.8 limit.
        assert 0.1 < peaks["curve1"] < 0.8
