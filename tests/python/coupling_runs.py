"""The strategy runs behind the "Coupling" checks (test_coupling.py) and `--step auto`'s
accuracy test (test_autostep.py), run once per test session: strategy d at communication steps
of 0.025, 0.1 and 1 ms over the first 35 s with `solver.max_step` of both FMUs at 0.025 ms (the
integrators take the same sub-steps in every run, so the differences are coupling errors only);
d as `strategy d` runs it (tangential, 1 ms), d with `coupler_line` at 0.1 and 1 ms, b and c
at the FMUs' own step limits; TrainLTD alone at
its 1 ms and at a 0.1 ms step limit (the difference of the two integrators). Two at a time: the
build machine has 2 cores.
"""
import concurrent.futures
import json
import os
import pathlib

import numpy as np

from test_master import read_master_csv, run_master

ROOT = pathlib.Path(__file__).resolve().parents[2]
WINDOW_S = 35
LIMIT = 2.5e-5
SPEED = "front.v"
FORCES = ("boundary.front.force", "boundary.rear.force")
WAGONS = (117, 118, 119, 120)
PEAKS = tuple(f"wagon[{w}].axle[1].right.YQ2m" for w in WAGONS)
SIGNALS = (SPEED, *FORCES, *PEAKS)
LIMITED = (2.5e-5, 1e-4, 1e-3)


class CriterionMissed(AssertionError):
    """A comparison missed its criterion: what the strict xfails expect, so that a run that
    fails (an AssertionError from run_master) is not taken for the expected miss."""


def system_in(fmu_dir, where):
    """The committed strategy-d system with its FMU sources in fmu_dir."""
    ssd = where / "strategy_d.ssd"
    system = (ROOT / "master" / "systems" / "strategy_d.ssd").read_text()
    ssd.write_text(system.replace("../../target/fmu/", str(fmu_dir) + "/"))
    return ssd


def limited_args(step):
    """`railcosim run` arguments of d with both FMUs' step limits at LIMIT."""
    return ("--step", step, "--start", f"train.solver.max_step={LIMIT}",
            "--start", f"wagons.solver.max_step={LIMIT}")


def read_series(path, prefix=""):
    header, data = read_master_csv(path)
    return {n.removeprefix(prefix): data[:, i] for i, n in enumerate(header)}


def run_all(railcosim, fmu_dir, base):
    for f in ("TrainLTD.fmu", "WagonGroup.fmu"):
        assert (fmu_dir / f).is_file(), f"{fmu_dir / f} not packed (tools/test packs it first)"
    ssd = system_in(fmu_dir, base)
    outputs = ",".join("wagons." + n for n in SIGNALS)

    def d_limited(step):
        return ("run", ssd, "--stop", WINDOW_S, *limited_args(step), "--output-interval", 0.01,
                "--outputs", outputs, "--out", base / f"d_limited_{step:g}")

    def strategy(which, *extra):
        tag = "_".join([which, *map(str, extra)]).replace("--", "")
        return ("strategy", which, "--stop", WINDOW_S, "--fmu-dir", fmu_dir, *extra, "--out", base / tag)

    def ltd_alone(max_step):
        return ("simulate", fmu_dir / "TrainLTD.fmu", "--stop", WINDOW_S, "--step", 1e-3,
                "--output-interval", 0.01, "--start", f"solver.max_step={max_step}",
                "--outputs", "group.front.force,group.rear.force,vehicle[120].v",
                "--out", base / f"ltd_{max_step:g}.csv")

    jobs = {("d", h): d_limited(h) for h in LIMITED}
    jobs |= {
        # The reference strategy d as `strategy d` runs it (tangential, 1 ms, the FMUs' own
        # step limits); test_strategy.py reads its summary and columns too.
        ("d_tan", 1e-3): strategy("d"),
        ("d_line", 1e-4): strategy("d", "--step", 1e-4, "--force-direction", "coupler_line"),
        ("d_line", 1e-3): strategy("d", "--step", 1e-3, "--force-direction", "coupler_line"),
        ("b", None): strategy("b"),
        ("c", None): strategy("c"),
        ("ltd", 1e-3): ltd_alone(1e-3),
        ("ltd", 1e-4): ltd_alone(1e-4),
    }
    workers = max(1, min(2, os.cpu_count() or 1))
    with concurrent.futures.ThreadPoolExecutor(workers) as pool:
        done = [pool.submit(run_master, railcosim, *args) for args in jobs.values()]
        for f in done:
            f.result()
    out = {}
    for key, args in jobs.items():
        where = pathlib.Path(args[args.index("--out") + 1])
        if key[0] == "ltd":
            out[key] = read_series(where)
            continue
        out[key] = read_series(where / "results.csv", "wagons.")
        out[key]["summary"] = json.loads((where / "summary.json").read_text())
        out[key]["dir"] = where
    return out


def differences(r, ref, peaks=PEAKS):
    """Largest differences of r from ref, as the plan's Coupling items measure them: wagon
    120's speed (m/s), the boundary forces (share of ref's peak), the peak outer-wheel YQ2m of
    `peaks`."""
    dv = np.max(np.abs(r[SPEED] - ref[SPEED]))
    peak = max(np.max(np.abs(ref[f])) for f in FORCES)
    df = max(np.max(np.abs(r[f] - ref[f])) for f in FORCES) / peak
    dyq = max(abs(np.max(r[c]) - np.max(ref[c])) for c in peaks)
    return np.array([dv, df, dyq])


def window(r, stop):
    """The rows of r up to `stop` s."""
    keep = r["time"] <= stop + 1e-9
    return {n: (v[keep] if isinstance(v, np.ndarray) else v) for n, v in r.items()}
