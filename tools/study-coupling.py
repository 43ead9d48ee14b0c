"""Coupling error of strategy d (issue 14, validation.md "Coupling"): the co-simulation of
TrainLTD and WagonGroup at communication steps of 1 ms and 0.1 ms against 0.025 ms, with the
step limit `solver.max_step` of both FMUs at 0.025 ms so that the differences are coupling
errors only (the integrators take the same sub-steps in every run).

Printed per signal: the largest difference over the run and its ratio to the criterion of
validation.md (at 0.1 ms: speed of wagon 120 within 0.01 m/s, boundary forces within 2 % of
their peak, peak YQ2m within 0.02; at 1 ms: 0.02 m/s, 5 %, 0.03).

    .venv/bin/python tools/study-coupling.py [STOP_S]      (default 16 s: into curve 1)

Needs target/release/railcosim and the packed FMUs (tools/test or the packer builds them).
"""
import csv
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
TARGET = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
RAILCOSIM = pathlib.Path(os.environ.get("RAILCOSIM", TARGET / "release" / "railcosim"))
FMU_DIR = pathlib.Path(os.environ.get("FMU_DIR", TARGET / "fmu"))
STOP = float(sys.argv[1]) if len(sys.argv) > 1 else 16.0
LIMIT = 2.5e-5
STEPS = (1e-3, 1e-4)
REFERENCE = 2.5e-5
SIGNALS = ("wagons.front.v", "wagons.boundary.front.force", "wagons.boundary.rear.force",
           "wagons.wagon[120].axle[1].right.YQ2m", "wagons.wagon[117].axle[1].right.YQ2m")
CRITERIA = {1e-4: (0.01, 0.02, 0.02), 1e-3: (0.02, 0.05, 0.03)}


def write_system(out):
    """The committed strategy-d system with its FMU sources in FMU_DIR."""
    system = (ROOT / "master" / "systems" / "strategy_d.ssd").read_text()
    ssd = out / "strategy_d.ssd"
    ssd.write_text(system.replace("../../target/fmu/", str(FMU_DIR) + "/"))
    return ssd


def run(ssd, step, out):
    cmd = [str(RAILCOSIM), "--no-progress", "run", str(ssd), "--stop", str(STOP), "--step", str(step),
           "--output-interval", "0.001", "--outputs", ",".join(SIGNALS), "--out", str(out / f"d_{step:g}"),
           "--start", f"train.solver.max_step={LIMIT}", "--start", f"wagons.solver.max_step={LIMIT}"]
    started = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    with open(out / f"d_{step:g}" / "results.csv", newline="") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    data = np.array([[float(x) for x in r] for r in rows[1:]])
    print(f"step {step * 1e3:.3f} ms: {time.perf_counter() - started:.1f} s wall", flush=True)
    return {name: data[:, i] for i, name in enumerate(header)}


def main():
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        ssd = write_system(tmp)
        ref = run(ssd, REFERENCE, tmp)
        runs = {h: run(ssd, h, tmp) for h in STEPS}
    peak_force = max(np.max(np.abs(ref[n])) for n in SIGNALS[1:3])
    print(f"\ndifferences against the communication step {REFERENCE * 1e3:.3f} ms over 0-{STOP:g} s"
          f" (solver.max_step {LIMIT * 1e3:.3f} ms in both FMUs; boundary force peak {peak_force:.0f} N)")
    for h in STEPS:
        r = runs[h]
        n = min(len(r["time"]), len(ref["time"]))
        dv = np.max(np.abs(r[SIGNALS[0]][:n] - ref[SIGNALS[0]][:n]))
        df = max(np.max(np.abs(r[s][:n] - ref[s][:n])) for s in SIGNALS[1:3]) / peak_force
        dyq = max(abs(np.max(r[s]) - np.max(ref[s])) for s in SIGNALS[3:])
        cv, cf, cyq = CRITERIA[h]
        print(f"  {h * 1e3:.3f} ms: speed {dv:.2e} m/s ({dv / cv:.2f} of its criterion), boundary forces"
              f" {df:.2%} of peak ({df / cf:.2f}), peak YQ2m {dyq:.4f} ({dyq / cyq:.2f})")


if __name__ == "__main__":
    main()
