"""`--step auto` on the reference co-simulation (issue 16): the strategy-d system with the
default tolerance against fixed communication steps of 0.1 ms and 0.025 ms over a window of the
scenario (WINDOW_S below; the reason for it there), measured as validation.md's "Coupling" items
measure it and as tools/study-coupling.py does (solver.max_step 0.025 ms in both FMUs, so that
the integrators take the same sub-steps in every run and the differences are coupling errors
only): the speed of wagon 120 (the group's front), the boundary forces as a share of their peak,
the peak YQ2m of wagons 120 and 117.

The reference is fixed 0.025 ms with first-order input interpolation (`--input-derivatives`):
the interpolated runs converge to it at second order (1 ms and 0.5 ms here, asserted), while
the held 0.025 ms run still carries the zero-order hold's first-order coupling error, 0.0024 %
of the peak force, five times that of 1 ms with derivatives; against the held run, held 0.1 ms
shares most of its error (same sign, first order) and looks better than it is (0.0037 %
against 0.0061 % from the converged reference; docs/master.md has the table).

Asserted: the error control's mechanics (every accepted estimate within the tolerance, the
step history consistent with the summary, rows on the output grid, rollbacks and early
rejections on a run at a tight tolerance), and the issue's accuracy target: auto with input
derivatives at its defaults (tolerance 3e-4, largest step 2 ms) no further from the reference
than fixed 0.1 ms in each item (peak YQ2m: than the larger of 0.1 ms's and the item's resolution,
YQ_RESOLUTION below; against the held run auto meets speed and forces and lies within that
resolution in peak YQ2m). auto runs with --step-quantum 0.025 ms, so that its steps keep
the FMUs' sub-steps too. Not asserted: time (tools/bench-autostep measures it).
"""
import concurrent.futures
import json

import numpy as np
import pytest

import coupling_runs as coupling_runs_module
from test_master import run_master

# The accuracy is compared over the first 12 s: wagon 120's leading wheelset enters curve 1 at
# 10.6 s, and from about 12 s on every run, whatever its step, drifts from every other by some
# 4 % of the peak force (the group's sensitivity at the tread-to-flange transition of its
# leading wheelsets, test_coupling.py), which no step size removes. The held fixed-step runs are
# the shared 35 s ones (coupling_runs.py), cut at WINDOW_S; the others run here over WINDOW_S.
WINDOW_S = 12
LIMIT = coupling_runs_module.LIMIT
SPEED = coupling_runs_module.SPEED
FORCES = coupling_runs_module.FORCES
PEAKS = ("wagon[120].axle[1].right.YQ2m", "wagon[117].axle[1].right.YQ2m")
# The peak YQ2m item does not resolve coupling error below this: the peak over 0-12 s is
# YQ2m's value at the window's end on its rise into curve 1, and held and interpolated runs at
# the same step and sub-step differ there by 1.68e-6 at 0.025 ms and 1.73e-6 at 0.0125 ms
# (docs/master.md), while their force and speed differences halve with the step: a difference
# that does not vanish as the step does is not a coupling error. Compared: max(0.1 ms's, this).
YQ_RESOLUTION = 2e-6
# The mechanics run: the former default tolerance, at which the controller rolls back, forces
# steps at --min-step where the boundary forces jump and rejects early (before the wagon group
# steps).
TIGHT = 3e-5


@pytest.fixture(scope="module")
def runs(fmu_dir, railcosim, coupling_runs, tmp_path_factory):
    ssd = coupling_runs_module.system_in(fmu_dir, tmp_path_factory.mktemp("system"))
    signals = ",".join("wagons." + n for n in (SPEED, *FORCES, *PEAKS))
    out = {}
    for name, step in (("fine_held", 2.5e-5), ("fixed", 1e-4)):
        out[name] = (None, coupling_runs_module.window(coupling_runs[("d", step)], WINDOW_S), None)
    # auto's steps whole multiples of the FMUs' sub-step limit, as 0.1 ms and 0.025 ms are: the
    # FMUs split a step into equal sub-steps of at most LIMIT, so any other step would change
    # their sub-step and the difference would include the integrators' (docs/master.md).
    auto = ("--input-derivatives", "--step-quantum", LIMIT)
    jobs = {
        "fine": ("2.5e-5", "--input-derivatives"),
        "d1": ("1e-3", "--input-derivatives"),
        "d05": ("5e-4", "--input-derivatives"),
        "auto": ("auto", *auto),
        "auto_tight": ("auto", *auto, "--tolerance", TIGHT),
    }
    dirs = {name: tmp_path_factory.mktemp(name) for name in jobs}

    def one(name):
        step, *extra = jobs[name]
        run_master(railcosim, "run", ssd, "--stop", WINDOW_S, *coupling_runs_module.limited_args(step),
                   *extra, "--output-interval", 0.01, "--outputs", signals, "--out", dirs[name])

    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        for f in [pool.submit(one, name) for name in jobs]:
            f.result()
    for name, d in dirs.items():
        out[name] = (d, coupling_runs_module.read_series(d / "results.csv", "wagons."),
                     json.loads((d / "summary.json").read_text()))
    return out


def test_every_run_has_the_same_10_ms_rows(runs):
    # So that the comparisons below compare like with like.
    ref = runs["fine"][1]
    for name in runs:
        r = runs[name][1]
        # The same 10 ms points, each run's time reached by its own sums of steps.
        assert r["time"].shape == ref["time"].shape, name
        assert np.allclose(r["time"], ref["time"], rtol=0, atol=1e-9), name
        for n in (SPEED, *FORCES, *PEAKS):
            assert r[n].shape == ref[n].shape and np.all(np.isfinite(r[n])), (name, n)


def test_the_reference_is_the_converged_solution(runs):
    ref = runs["fine"][1]
    diff = {n: coupling_runs_module.differences(runs[n][1], ref, PEAKS) for n in ("d1", "d05", "fine_held")}
    print(f"\n0-{WINDOW_S} s against 0.025 ms with input derivatives: " +
          ", ".join(f"{n} {d}" for n, d in diff.items()))
    # Second order: halving the step quarters the force difference (measured 0.00049 % ->
    # 0.00012 %, 4.1x; first order would give 2x: asserted above 3x).
    assert diff["d05"][1] * 3 < diff["d1"][1], diff
    # The held 0.025 ms run is further from it than 1 ms with derivatives (measured 0.0024 %
    # against 0.00049 %): the zero-order hold's first-order error, which the held 0.1 ms run
    # shares. Asserted 2x.
    assert diff["d1"][1] * 2 < diff["fine_held"][1], diff
    # And the held runs approach it as their step shrinks (0.1 ms: 0.0061 %, 0.025 ms: 0.0024 %;
    # asserted 1.5x).
    held_01 = coupling_runs_module.differences(runs["fixed"][1], ref, PEAKS)
    assert diff["fine_held"][1] * 1.5 < held_01[1], (diff, held_01)


def test_auto_is_no_further_from_0_025_ms_than_0_1_ms_is(runs):
    ref = runs["fine"][1]
    auto = coupling_runs_module.differences(runs["auto"][1], ref, PEAKS)
    fixed = coupling_runs_module.differences(runs["fixed"][1], ref, PEAKS)
    held = runs["fine_held"][1]
    steps = runs["auto"][2]["autostep"]
    print(f"\n0-{WINDOW_S} s against 0.025 ms with input derivatives: auto {auto} "
          f"({steps['accepted']} steps, {steps['rejected']} rejected), 0.1 ms {fixed}; "
          f"against held 0.025 ms: auto {coupling_runs_module.differences(runs['auto'][1], held, PEAKS)}, "
          f"0.1 ms {coupling_runs_module.differences(runs['fixed'][1], held, PEAKS)}")
    fixed[2] = max(fixed[2], YQ_RESOLUTION)
    for what, a, f in zip(("speed (m/s)", "boundary forces (of peak)", "peak YQ2m"), auto, fixed):
        if not a <= f:
            raise coupling_runs_module.CriterionMissed(f"{what}: auto {a:.3e} against 0.1 ms {f:.3e}")


@pytest.mark.parametrize("name", ["auto", "auto_tight"])
def test_auto_keeps_every_accepted_estimate_within_the_tolerance(runs, name):
    d, series, s = runs[name]
    a = s["autostep"]
    hist = np.loadtxt(d / "steps.csv", delimiter=",", skiprows=1, ndmin=2)
    assert len(hist) == a["accepted"] == s["steps"]
    # Above the tolerance only steps forced at the smallest step: the boundary forces jump at a
    # few isolated instants (9.045 s, 9.33 s, ...) by more than the tolerance whatever the
    # step (measured: 6-10 such steps over 12-16 s).
    over = hist[:, 2] > a["tolerance"]
    assert np.all(hist[over, 1] <= a["min_step"] * (1 + 1e-6)), hist[over]
    assert over.sum() == a["forced"]
    assert a["error_peak"] == hist[:, 2].max()
    # Each rejection counted once in the history.
    assert int(hist[:, 3].sum()) == a["rejected"]
    if name == "auto_tight":
        # Rolled back and retried somewhere (measured 338 rejections over the 12 s).
        assert a["rejected"] >= 1, a
        # TrainLTD steps first and its boundary forces decide every rejection on this system
        # (measured: all), so each is taken before the wagon group steps.
        assert a["rejected_early"] == a["rejected"], a
    assert np.isclose(hist[:, 1].min(), a["smallest_step"]) and np.isclose(hist[:, 1].max(), a["largest_step"])
    # The steps tile the run: they end where the next begins, at the stop time.
    ends = hist[:, 0]
    assert np.allclose(np.diff(np.concatenate(([0.0], ends))), hist[:, 1], rtol=0, atol=1e-12)
    assert abs(ends[-1] - WINDOW_S) < 1e-9
    # The rows stay on the 10 ms grid.
    assert np.allclose(series["time"], np.arange(len(series["time"])) * 0.01, rtol=0, atol=1e-9)
    # Within its bounds (auto's default largest step 2 ms, which it keeps most of the time
    # over these 12 s), and varied at the tight tolerance.
    assert a["largest_step"] <= a["max_step"] * (1 + 1e-9), a
    if name == "auto_tight":
        assert a["smallest_step"] < a["largest_step"], a
    # Every step and every step end a whole number of quanta (up to the rounding of decimal
    # multiples), the smallest step one quantum.
    assert a["quantum"] == LIMIT and a["min_step"] == LIMIT, a
    for col in (0, 1):
        n = hist[:, col] / LIMIT
        assert np.all(np.abs(n - np.round(n)) <= 1e-9 * np.maximum(n, 1)), hist[np.argmax(np.abs(n - np.round(n)))]
