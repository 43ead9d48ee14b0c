"""WagonGroup.fmu through the reference track's first curve (issue 12, "Show"): strategy a by hand.

TrainLTD.fmu runs alone (the whole train, group.external = false) for the first 35 s; its
boundary forces and the neighbours' pivots, recorded at every 1 ms communication point, drive
WagonGroup.fmu alone in fmpy (input table). Checked here:

* the quasi-static curving balance of every wagon in the circular part of curve 1 (R 200 m, cant
  160 mm): the lateral rail forces plus the lateral components of the coupler forces balance
  m (v^2/R cos(phi) - g sin(phi)) within 2 % (the validation criterion);
* `railcosim simulate` with the same input CSV gives the same outputs as fmpy, bit for bit;
* FMU state: saved at 5 s, run to 6 s, restored, run to 6 s again: identical outputs.

The peaks of YQ2m per wagon in curve 1 and the leading wheelsets' y and yaw are printed (-s).
Wagon 120 is in curve 1 from about 11 s to 32 s (km 28.00-28.40 from km 27.80 at 18.5 m/s).
"""
import csv
import math
import pathlib
import tomllib

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.util import read_csv

from test_master import assert_bitwise_equal, read_master_csv, run_master

ROOT = pathlib.Path(__file__).resolve().parents[2]
WAGON_TOML = ROOT / "fmu-wagons" / "resources" / "wagon.toml"
TRAIN_TOML = ROOT / "fmu-ltd" / "resources" / "train4.toml"
WAGONS = (117, 118, 119, 120)
SIDES = ("left", "right")
STEP = 1e-3
STOP = 35.0
G = 9.81  # m/s^2, as the scenario's gravity

# The group's inputs and the TrainLTD outputs that feed them (DESIGN.md's coupling table).
COUPLING = {
    "front.force": "group.front.force",
    "rear.force": "group.rear.force",
    "front.neighbour.s": "group.front.neighbour.s",
    "rear.neighbour.s": "group.rear.neighbour.s",
    "front.neighbour.y": "group.front.neighbour.y",
    "rear.neighbour.y": "group.rear.neighbour.y",
}


def wheel(k, j, side, f):
    return f"wagon[{k}].axle[{j}].{side}.{f}"


def axle(k, j, f):
    return f"wagon[{k}].axle[{j}].{f}"


@pytest.fixture(scope="module")
def fmus(fmu_dir):
    train, group = fmu_dir / "TrainLTD.fmu", fmu_dir / "WagonGroup.fmu"
    for p in (train, group):
        assert p.exists(), f"{p} is missing: run `cargo run --release -p tools -- package` first"
    return str(train), str(group)


@pytest.fixture(scope="module")
def boundary(fmus):
    """The input table recorded from the standalone train at every communication point."""
    train, _ = fmus
    r = simulate_fmu(train, stop_time=STOP, output_interval=STEP, output=list(COUPLING.values()))
    table = np.zeros(len(r), dtype=[("time", float)] + [(k, float) for k in COUPLING])
    table["time"] = r["time"]
    for ours, theirs in COUPLING.items():
        table[ours] = r[theirs]
    return table


@pytest.fixture(scope="module")
def curve_run(fmus, boundary):
    _, group = fmus
    outputs = ["front.v", "boundary.front.force", "boundary.rear.force"]
    outputs += [f"coupler[{k}].force" for k in WAGONS[:-1]]
    outputs += [f"wagon[{k}].s" for k in WAGONS]
    for k in WAGONS:
        for j in range(1, 5):
            outputs += [axle(k, j, f) for f in ("sumY", "y", "yaw", "s", "curvature")]
            outputs += [wheel(k, j, s, "YQ2m") for s in SIDES]
    return simulate_fmu(group, stop_time=STOP, output_interval=STEP, input=boundary, output=outputs)


def test_curving_balance_per_wagon_in_curve_1(curve_run):
    r = curve_run
    wagon = tomllib.loads(WAGON_TOML.read_text())
    train = tomllib.loads(TRAIN_TOML.read_text())
    circle = next(h for h in train["route"]["horizontal"] if h["kind"] == "circular")
    radius, cant, start, end = circle["radius"], circle["cant"], circle["from"], circle["to"]
    phi = math.asin(cant / train["route"]["cant_base"])
    m = (wagon["carbody"]["mass"] + 2 * wagon["bolster"]["mass"] + 4 * wagon["side_frame"]["mass"]
         + 4 * wagon["wheelset"]["mass"])
    geo = wagon["geometry"]
    c, a = geo["bogie_centre_offset"], geo["coupler_pivot_offset"]
    # The carbody rides on the chord between its bogie centres: its centreline lies inward of the
    # track by R (1 - cos(c / R)); the coupler pivots sit on it at +-a from the carbody centre.
    inset = radius * (1.0 - math.cos(c / radius))
    t = r["time"]
    s = {k: r[f"wagon[{k}].s"] for k in WAGONS}

    def point(s_arc, ahead, inward):
        # Global position (curve centre at the origin, left-hand curve: inward = toward the
        # centre) of a point `ahead` along the tangent at arc `s_arc`, `inward` off the track.
        th = s_arc / radius
        radial = np.stack([np.cos(th), np.sin(th)])
        tangent = np.stack([-np.sin(th), np.cos(th)])
        return (radius - inward) * radial + ahead * tangent

    def inward(s_arc):
        th = s_arc / radius
        return -np.stack([np.cos(th), np.sin(th)])

    # Lateral (inward) components of the couplers on each wagon: inner couplers point to point
    # between pivots; the boundary forces along the track tangent at the pivot (tangential mode),
    # which lies a / R off the wagon's own tangent.
    pull = {k: np.zeros_like(t) for k in WAGONS}
    for i, k in enumerate(WAGONS[:-1]):
        ahead = WAGONS[i + 1]
        p_rear = point(s[k], a, inset)          # front pivot of wagon k
        p_front = point(s[ahead], -a, inset)    # rear pivot of the wagon ahead
        e = p_front - p_rear
        e /= np.linalg.norm(e, axis=0)
        f = r[f"coupler[{k}].force"]
        pull[k] += f * np.sum(e * inward(s[k]), axis=0)
        pull[ahead] -= f * np.sum(e * inward(s[ahead]), axis=0)
    pull[120] += r["boundary.front.force"] * math.sin(a / radius)
    pull[117] += r["boundary.rear.force"] * math.sin(a / radius)

    print()
    for k in WAGONS:
        first = axle(k, 1, "s")
        last = axle(k, 4, "s")
        # Every wheelset of the wagon in the circle, 10 m clear of the transitions at both ends
        # (the bogies settle within a few metres of a curvature change).
        window = (r[last] > start + 10.0) & (r[first] < end - 10.0)
        assert window.sum() > 5000, f"wagon {k}: only {window.sum()} samples in the circle"
        assert np.allclose(r[axle(k, 2, "curvature")][window], 1.0 / radius, rtol=1e-9)
        v = np.gradient(s[k], t)
        rails = -sum(r[axle(k, j, "sumY")] for j in range(1, 5))   # rail on wheels, left positive
        need = m * (v**2 / radius * math.cos(phi) - G * math.sin(phi))
        got, want = np.mean((rails + pull[k])[window]), np.mean(need[window])
        print(f"wagon {k}: rails {np.mean(rails[window]):.0f} N + couplers {np.mean(pull[k][window]):.0f} N"
              f" = {got:.0f} N vs m (v^2/R cos phi - g sin phi) = {want:.0f} N ({got / want - 1:+.2%});"
              f" peak YQ2m {max(np.max(r[wheel(k, j, sd, 'YQ2m')]) for j in range(1, 5) for sd in SIDES):.3f};"
              f" leading wheelset y {np.mean(r[axle(k, 1, 'y')][window]) * 1e3:.2f} mm,"
              f" yaw {np.mean(r[axle(k, 1, 'yaw')][window]) * 1e3:.2f} mrad")
        # 2 %: validation.md's criterion; the window mean removes the bogies' oscillation about
        # the steady state, the speed change over it (traction) is in v.
        assert abs(got / want - 1.0) < 0.02, f"wagon {k}: {got:.0f} N vs {want:.0f} N"


def write_table(path, table):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(table.dtype.names)
        for row in table:
            w.writerow([repr(float(x)) for x in row])


def test_railcosim_equals_fmpy_bit_for_bit(fmus, boundary, railcosim, tmp_path):
    _, group = fmus
    assert railcosim.is_file(), f"{railcosim} is missing: cargo build --release -p master"
    stop = 2.0
    table = boundary[boundary["time"] <= stop + 1e-12]
    inp, out = tmp_path / "boundary.csv", tmp_path / "master.csv"
    write_table(inp, table)
    names = ["front.v", "boundary.front.force", "coupler[118].force",
             wheel(120, 1, "left", "Q"), wheel(120, 1, "right", "Y"), wheel(117, 4, "right", "YQ2m"),
             axle(120, 1, "y"), axle(119, 3, "yaw"), "wagon[118].roll"]
    run_master(railcosim, "simulate", group, "--stop", stop, "--step", STEP, "--input", inp,
               "--outputs", ",".join(names), "--out", out)
    header, data = read_master_csv(out)
    theirs = simulate_fmu(group, stop_time=stop, output_interval=STEP, input=read_csv(str(inp)), output=names)
    assert header == ["time"] + names
    assert_bitwise_equal(header, data, theirs)

def test_restored_state_continues_bit_for_bit(fmus):
    _, group = fmus
    md = read_model_description(group)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    watched = [vr[n] for n in ("front.s", "front.v", "coupler[118].force", "wagon[119].roll",
                               wheel(120, 1, "left", "Q"), wheel(118, 2, "right", "YQ2m"),
                               axle(117, 4, "yaw"), axle(120, 1, "y"))]
    slave = FMU2Slave(guid=md.guid, unzipDirectory=_unzip(group),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="state")
    slave.instantiate()
    try:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        # A pull of 150 kN at the front and 100 kN at the rear, so the wagons are not at rest
        # relative to their start (the filters and windows of YQ2m carry a history).
        slave.setReal([vr["front.force"], vr["rear.force"]], [150e3, 100e3])
        t, n = 0.0, 0
        while n < 5000:
            slave.doStep(t, STEP)
            n += 1
            t = n * STEP
        saved = slave.getFMUstate()
        blob = slave.serializeFMUstate(saved)

        def run_to_6():
            t, k, seen = 5.0, 5000, []
            while k < 6000:
                slave.doStep(t, STEP)
                k += 1
                t = k * STEP
                seen.append(slave.getReal(watched))
            return np.array(seen)

        first = run_to_6()
        slave.setFMUstate(saved)
        second = run_to_6()
        restored = slave.deSerializeFMUstate(blob)
        slave.setFMUstate(restored)
        third = run_to_6()
        slave.freeFMUstate(saved)
        slave.freeFMUstate(restored)
        assert np.any(first[-1] != first[0]), "the state did not move between 5 s and 6 s"
        assert np.array_equal(first.view(np.int64), second.view(np.int64)), "restored state diverged"
        assert np.array_equal(first.view(np.int64), third.view(np.int64)), "deserialized state diverged"
        slave.terminate()
    finally:
        slave.freeInstance()


def _unzip(fmu):
    from fmpy import extract
    return extract(fmu)
