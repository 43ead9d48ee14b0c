"""`railcosim study` on the packed FMUs (target/fmu), over a short window (1 s: the group stays
on the straight, so no curve; the 260 s study is a benchmark, not a test).

* all four strategies run (a, b, c at 1 ms, d at 1 ms and 0.1 ms), the command succeeds;
* one folder per run with its results.csv (the strategies' columns at 0.01 s);
* summary.json is {"runs": [...]}, one summary per completed run in the design's schema;
* report.md has the seed's Tables 1 and 2 beside the runs, the limits, the differences from
  strategy b and every plot; the plots are PNG files of the expected size with something drawn
  on them.
"""
import json
import struct

import pytest

from test_master import read_master_csv, run_master

STOP = 1.0
STEPS = (0.001, 0.0001)
LABELS = ["a", "b", "c", "d-0.001", "d-0.0001"]
WAGONS = [117, 118, 119, 120]
PLOTS = {"speed_wagon120.png": 1, "yq_wagon120.png": 1, "yq_wagon118.png": 1,
         "boundary_forces.png": 2}
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def study(railcosim, fmu_dir, tmp_path_factory):
    for f in ("TrainLTD.fmu", "WagonGroup.fmu"):
        assert (fmu_dir / f).is_file(), f"{fmu_dir / f} not packed (tools/test packs it first)"
    out = tmp_path_factory.mktemp("study")
    r = run_master(railcosim, "study", "--out", out, "--stop", STOP, "--strategies", "a,b,c,d",
                   "--steps", ",".join(map(str, STEPS)), "--fmu-dir", fmu_dir, check=False)
    return out, r


def test_study_runs_all_four_strategies(study):
    out, r = study
    assert r.returncode == 0, r.stderr
    runs = json.loads((out / "summary.json").read_text())["runs"]
    assert [(s["strategy"], s["step"]) for s in runs] == \
        [("a", 0.001), ("b", 0.001), ("c", 0.001), ("d", 0.001), ("d", 0.0001)]
    assert "panic" not in r.stderr


def test_every_completed_run_has_its_csv_and_summary(study):
    out, r = study
    assert "panic" not in r.stderr
    assert (out / "report.md").is_file(), r.stderr
    runs = json.loads((out / "summary.json").read_text())["runs"]
    done = {s["strategy"] for s in runs}
    assert done == {"a", "b", "c", "d"}, r.stderr
    by_label = {}
    for s in runs:
        label = s["strategy"] if s["strategy"] != "d" else f"d-{s['step']}"
        by_label[label] = s
    assert sorted(by_label) == sorted(LABELS)
    for label, s in by_label.items():
        for key in ("strategy", "force_direction", "step", "simulated_s", "init_s", "wall_s",
                    "cpu_s", "rt_factor", "steps", "bodies", "dofs", "peak_yq"):
            assert key in s, (label, key)
        assert ("order" in s) == (s["strategy"] == "d"), label
        assert s["force_direction"] == "tangential"
        assert s["simulated_s"] == STOP and s["steps"] == round(STOP / s["step"])
        assert s["rt_factor"] == pytest.approx(s["wall_s"] / s["simulated_s"], rel=1e-12)
        assert sorted(s["peak_yq"]) == [f"wagon{w}" for w in WAGONS]
        # 1 s on the straight: no curve yet (the first starts after about 11 s).
        assert all(v == {} for v in s["peak_yq"].values())
        header, data = read_master_csv(out / label / "results.csv")
        assert len(header) == 1 + 133 and data.shape[0] == round(STOP / 0.01) + 1, label
        # The run's own summary is the one in the study's.
        assert json.loads((out / label / "summary.json").read_text()) == s
    # The group's model as the strategies define it (validation: 248 / 487 / 257 DOF).
    dofs = {"a": 248, "b": 487, "c": 257, "d-0.001": 248, "d-0.0001": 248}
    for label, s in by_label.items():
        assert s["dofs"] == dofs[label], label


def png_size(path):
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE, f"{path.name} is not a PNG"
    assert data[12:16] == b"IHDR"
    width, height = struct.unpack(">II", data[16:24])
    return width, height, len(data)


def test_report_and_plots(study, tmp_path):
    out, r = study
    assert r.returncode == 0, r.stderr
    report = (out / "report.md").read_text()
    # Every planned run is named, completed or not; a failed one with its reason.
    for label in LABELS:
        assert f"| {label} |" in report, label
    for section in ("## Table 1", "## Table 2", "## Peak Y/Q", "## Differences from the reference run"):
        assert section in report, section
    # The seed's own figures beside the runs (Table 1: b 283 bodies / 487 DOF, the seed's and
    # the run's, c 53 / 257; Table 2: d at 1 ms 14517.0 s wall as printed; a's printed RT
    # factor 0.45 and its wall clock over 260 s, 0.47).
    assert "| 283 | 487 | b | 283 | 487 |" in report and "| 53 | 257 | c | 53 | 257 |" in report
    assert "| 14517.0 |" in report and "0.45 / 0.47" in report
    assert "Nadal" in report and "1.34" in report and "Limit 0.8" in report
    assert "Alves Correa" in report
    assert "Against strategy b (run b)" in report
    # Every run but b in the differences table, with numbers in its cells.
    for label in LABELS:
        if label != "b":
            row = next(l for l in report.splitlines() if l.startswith(f"| {label} | 0."))
            assert "no common time" not in row, row
    for name, panels in PLOTS.items():
        assert f"]({name})" in report, name
        width, height, size = png_size(out / name)
        assert (width, height) == (1200, 500 * panels), name
        # A blank 1200 x 500 white PNG is under 5 kB; axes, labels and lines make it larger.
        assert size > 20_000, (name, size)


def test_a_failed_run_is_named_and_left_out(railcosim, fmu_dir, tmp_path):
    """d fails (a corrupt strategy_d.ssp beside copies of both FMUs), a runs: exit status 1,
    the failed run named on stderr and in report.md, summary.json without it."""
    fmus = tmp_path / "fmus"
    fmus.mkdir()
    for f in ("TrainLTD.fmu", "WagonGroup.fmu"):
        (fmus / f).write_bytes((fmu_dir / f).read_bytes())
    (fmus / "strategy_d.ssp").write_bytes(b"not a zip archive")
    out = tmp_path / "study"
    r = run_master(railcosim, "study", "--out", out, "--stop", 0.5, "--strategies", "a,d",
                   "--steps", "0.001", "--fmu-dir", fmus, check=False)
    assert r.returncode == 1, r.stderr
    assert "panic" not in r.stderr
    assert "study is incomplete" in r.stderr and "d-0.001: " in r.stderr, r.stderr
    assert "strategy_d.ssp" in r.stderr, r.stderr
    report = (out / "report.md").read_text()
    assert "Runs that failed" in report
    failed = [l for l in report.splitlines() if l.startswith("- d-0.001: ")]
    assert len(failed) == 1 and "strategy_d.ssp" in failed[0], report
    runs = json.loads((out / "summary.json").read_text())["runs"]
    assert [s["strategy"] for s in runs] == ["a"]
    assert (out / "a" / "results.csv").is_file()
