"""WagonGroup.fmu through fmpy: validation of the modelDescription (the frozen table's
variables, enumerations, nominal values), and 0.5 s alone on tangent track with zero boundary
forces: the 32 wheel loads within 1 % of 130 t g / 8 and |Y/Q| below 0.1 (issue 12).

Run after packing: cargo run --release -p tools -- package
    .venv/bin/python -m pytest tests/python/test_wagon_group.py -s
"""
import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

WAGONS = (117, 118, 119, 120)
SIDES = ("left", "right")
Q_STATIC = 130e3 * 9.81 / 8  # N: wagon 130 t gross on 8 wheels, g = 9.81 m/s^2 (train4.toml)


@pytest.fixture(scope="module")
def fmu(fmu_dir):
    path = fmu_dir / "WagonGroup.fmu"
    assert path.exists(), f"{path} is missing: run `cargo run --release -p tools -- package` first"
    return str(path)


def wheel(k, j, side, f):
    return f"wagon[{k}].axle[{j}].{side}.{f}"


def test_model_description_is_valid(fmu):
    assert validate_fmu(fmu) == []
    md = read_model_description(fmu)
    names = {v.name: v for v in md.modelVariables}
    assert md.coSimulation.modelIdentifier == "WagonGroup"
    assert names["front.force"].causality == "input"
    assert names["bodies"].causality == "calculatedParameter"
    assert names["rest_of_train"].declaredType.name == "RestOfTrain"
    items = [i.name for i in names["boundary.force_direction"].declaredType.items]
    assert items == ["tangential", "coupler_line"]
    assert all(o.dependencies == [] for o in md.outputs)
    for name, nominal in [("front.force", 1e5), ("rear.neighbour.s", 3e4),
                          ("front.neighbour.y", 0.1), ("front.v", 20.0),
                          ("boundary.front.force", 1e5)]:
        assert float(names[name].nominal) == nominal, name
    assert wheel(117, 4, "right", "YQ2m") in names


def test_tangent_run_holds_the_static_wheel_loads(fmu):
    loads = [wheel(k, j, s, "Q") for k in WAGONS for j in range(1, 5) for s in SIDES]
    ratios = [wheel(k, j, s, "YQ") for k in WAGONS for j in range(1, 5) for s in SIDES]
    r = simulate_fmu(fmu, stop_time=0.5, output_interval=1e-3,
                     output=loads + ratios + ["front.s", "dofs"])
    assert len(r) == 501
    # 1 %: the quasi-static start is an equilibrium (a wrong load share or an unsettled start
    # misses by several %); the symmetric group on tangent track has no lateral excitation.
    for n in loads:
        assert np.all(np.abs(r[n] / Q_STATIC - 1.0) < 0.01), n
    for n in ratios:
        assert np.all(np.abs(r[n]) < 0.1), n
    # Wagon 120 starts at km 27.80 at 18.5 m/s (train4.toml): 9.25 m in 0.5 s.
    assert abs(r["front.s"][-1] - (27800.0 + 18.5 * 0.5)) < 0.05
    assert r["dofs"][0] > 200
