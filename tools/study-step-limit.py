"""Convergence of WagonGroup.fmu with its step limit `solver.max_step` (issue 10).

The group runs alone from the scenario's start into curve 1 (default 16 s: tangent, the 50 m
transition from about 11 s, the circle from about 13.7 s for wagon 120), driven by the boundary
forces and neighbour pivots of a standalone TrainLTD run recorded at every 1 ms communication
point (strategy a). The step limit takes 0.2, 0.1, 0.05 ms against 0.025 ms as the reference;
printed per signal: the largest difference over the run and the difference of the means over the
last 2 s (the circle), so a first-order scheme shows its error halving with the step.

    .venv/bin/python tools/study-step-limit.py [STOP_S]

Needs target/fmu/TrainLTD.fmu and WagonGroup.fmu (cargo run --release -p tools -- package).
"""
import os
import pathlib
import sys
import time

import numpy as np
from fmpy import simulate_fmu

ROOT = pathlib.Path(__file__).resolve().parents[1]
FMU_DIR = pathlib.Path(os.environ.get("FMU_DIR", ROOT / "target" / "fmu"))
STOP = float(sys.argv[1]) if len(sys.argv) > 1 else 16.0
STEP = 1e-3
LIMITS = (2e-4, 1e-4, 5e-5)
REFERENCE = 2.5e-5
COUPLING = ("front.force", "rear.force", "front.neighbour.s", "rear.neighbour.s",
            "front.neighbour.y", "rear.neighbour.y")
SIGNALS = ("front.v", "coupler[119].force", "wagon[120].axle[1].y", "wagon[120].axle[1].yaw",
           "wagon[120].axle[1].left.Q", "wagon[120].axle[1].right.Q", "wagon[120].axle[1].right.Y",
           "wagon[120].axle[1].sumY", "wagon[120].axle[1].right.YQ2m", "wagon[117].axle[4].left.Y",
           "wagon[119].roll")


def main():
    train = simulate_fmu(str(FMU_DIR / "TrainLTD.fmu"), stop_time=STOP, output_interval=STEP,
                         output=[f"group.{n}" for n in COUPLING])
    table = np.zeros(len(train), dtype=[("time", float)] + [(n, float) for n in COUPLING])
    table["time"] = train["time"]
    for n in COUPLING:
        table[n] = train[f"group.{n}"]
    runs = {}
    for h in (REFERENCE,) + LIMITS:
        started = time.perf_counter()
        runs[h] = simulate_fmu(str(FMU_DIR / "WagonGroup.fmu"), stop_time=STOP, output_interval=STEP,
                               input=table, start_values={"solver.max_step": h}, output=list(SIGNALS))
        print(f"solver.max_step {h * 1e3:.3f} ms: {time.perf_counter() - started:.1f} s wall", flush=True)
    print(f"\npeaks per run (value at time):")
    for n in ("wagon[120].axle[1].right.Q", "wagon[120].axle[1].right.Y", "wagon[120].axle[1].right.YQ2m"):
        print(f"  {n}: " + ", ".join(
            f"{h * 1e3:.3f} ms {np.max(runs[h][n]):.4g} at {runs[h]['time'][np.argmax(runs[h][n])]:.3f} s"
            for h in (REFERENCE,) + LIMITS))
    if os.environ.get("STUDY_SAVE"):
        np.savez(os.environ["STUDY_SAVE"], **{f"{h:g}": runs[h] for h in runs})
    ref = runs[REFERENCE]
    tail = ref["time"] >= STOP - 2.0
    print(f"\ndifferences against solver.max_step = {REFERENCE * 1e3:.3f} ms over 0-{STOP:g} s"
          " (max |diff| over the run / |diff of the means| over the last 2 s)")
    print(f"{'signal':34}" + "".join(f"{h * 1e3:>22.3f} ms" for h in LIMITS) + f"{'ref. mean (last 2 s)':>24}")
    for n in SIGNALS:
        cells = []
        for h in LIMITS:
            d = runs[h][n] - ref[n]
            cells.append(f"{np.max(np.abs(d)):11.4g} /{abs(np.mean(d[tail])):9.3g}")
        print(f"{n:34}" + "".join(f"{c:>25}" for c in cells) + f"{np.mean(ref[n][tail]):24.6g}")


if __name__ == "__main__":
    main()
