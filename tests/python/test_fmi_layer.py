"""The FMI 2.0 layer as an importer sees it, for every packed FMU (product and test): fmpy's
validation, the exported symbols, fmpy.simulate_fmu, the state machine, the GUID check, thread
safety, FMU state round trips; and with the Stepper test FMU, panics and log formatting."""
import math
import os
import pathlib
import re
import shutil
import subprocess
import threading

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from conftest import packed_fmus

FMI2_FUNCTIONS = """
fmi2GetTypesPlatform fmi2GetVersion fmi2SetDebugLogging fmi2Instantiate fmi2FreeInstance
fmi2SetupExperiment fmi2EnterInitializationMode fmi2ExitInitializationMode fmi2Terminate fmi2Reset
fmi2GetReal fmi2GetInteger fmi2GetBoolean fmi2GetString fmi2SetReal fmi2SetInteger fmi2SetBoolean
fmi2SetString fmi2GetFMUstate fmi2SetFMUstate fmi2FreeFMUstate fmi2SerializedFMUstateSize
fmi2SerializeFMUstate fmi2DeSerializeFMUstate fmi2GetDirectionalDerivative
fmi2SetRealInputDerivatives fmi2GetRealOutputDerivatives fmi2DoStep fmi2CancelStep fmi2GetStatus
fmi2GetRealStatus fmi2GetIntegerStatus fmi2GetBooleanStatus fmi2GetStringStatus
""".split()

FMUS = packed_fmus()
ids = [p.stem for p in FMUS]
OK, ERROR = 0, 3

pytestmark = pytest.mark.skipif(not FMUS, reason="no packed FMU: run `cargo run --release -p tools -- package`")


def test_34_functions_listed():
    assert len(FMI2_FUNCTIONS) == 34 and len(set(FMI2_FUNCTIONS)) == 34


class Run:
    """One FMU instance driven step by step with fmpy's low-level API."""

    def __init__(self, path, name="inst", guid=None, callbacks=None, logging_on=False, start=None):
        self.md = read_model_description(str(path))
        self.dir = extract(str(path))
        self.fmu = FMU2Slave(
            guid=guid or self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.fmu.instantiate(callbacks=callbacks, loggingOn=logging_on)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.outputs = [v.valueReference for v in self.md.modelVariables
                        if v.causality == "output" and v.type == "Real"]
        self.start = start or {}
        self.t = 0.0

    def init(self):
        self.fmu.setupExperiment(startTime=0.0)
        for name, value in self.start.items():
            self.fmu.setReal([self.vr[name]], [value])
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        return self

    def steps(self, n, h):
        for _ in range(n):
            self.fmu.doStep(self.t, h)
            self.t += h
        return np.array(self.fmu.getReal(self.outputs))

    def free(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def step_of(path):
    md = read_model_description(str(path))
    de = md.defaultExperiment
    return float(de.stepSize) if de is not None and de.stepSize else 1e-3


@pytest.mark.parametrize("path", FMUS, ids=ids)
def test_fmpy_validate_reports_no_problem(path):
    assert validate_fmu(str(path)) == []


def binary(path, platform):
    md = read_model_description(str(path))
    ext = {"linux64": "so", "win64": "dll"}[platform]
    return pathlib.Path(extract(str(path))) / "binaries" / platform / f"{md.coSimulation.modelIdentifier}.{ext}"


@pytest.mark.parametrize("path", FMUS, ids=ids)
def test_linux64_exports_exactly_the_34_functions(path):
    out = subprocess.run(["nm", "-D", "--defined-only", str(binary(path, "linux64"))],
                         check=True, capture_output=True, text=True).stdout
    exported = {line.split()[-1] for line in out.splitlines() if line.strip()}
    assert exported == set(FMI2_FUNCTIONS)


# Rust's own floor, and what RHEL/Rocky 8 (2.28) and Ubuntu 20.04 (2.31) hosts satisfy.
GLIBC_BASELINE = (2, 17)


@pytest.mark.parametrize("path", FMUS, ids=ids)
def test_linux64_needs_no_glibc_above_2_17(path):
    out = subprocess.run(["objdump", "-T", str(binary(path, "linux64"))],
                         check=True, capture_output=True, text=True).stdout
    versions = {tuple(int(x) for x in v.split(".")) for v in re.findall(r"GLIBC_([0-9.]+)", out)}
    assert versions, "the library links glibc: its symbol versions must be listed"
    assert max(versions) <= GLIBC_BASELINE, f"needs GLIBC_{'.'.join(map(str, max(versions)))}"


def pe_exports(dll):
    """The export table of a PE DLL, read with mingw-w64's objdump (installed by tools/setup.sh)."""
    objdump = shutil.which("x86_64-w64-mingw32-objdump") or "objdump"
    out = subprocess.run([objdump, "-p", str(dll)], check=True, capture_output=True, text=True).stdout
    table = out.split("[Ordinal/Name Pointer] Table", 1)[1]
    names = set()
    for line in table.splitlines()[1:]:
        m = re.match(r"\s*\[\s*\d+\]\s+(\S+)", line)
        if not m:
            break
        names.add(m.group(1))
    return names


@pytest.mark.parametrize("path", FMUS, ids=ids)
def test_win64_dll_exports_exactly_the_34_functions(path):
    dll = binary(path, "win64")
    assert dll.is_file(), "every FMU carries binaries/win64"
    assert pe_exports(dll) == set(FMI2_FUNCTIONS)


@pytest.mark.parametrize("path", FMUS, ids=ids)
def test_win64_dll_needs_only_windows_system_dlls(path):
    # No mingw runtime (libgcc_s, libwinpthread) a Windows host would lack.
    objdump = shutil.which("x86_64-w64-mingw32-objdump") or "objdump"
    out = subprocess.run([objdump, "-p", str(binary(path, "win64"))],
                         check=True, capture_output=True, text=True).stdout
    dlls = {d.lower() for d in re.findall(r"DLL Name: (\S+)", out)}
    assert dlls and all(d in WINDOWS_SYSTEM_DLLS or d.startswith("api-ms-win-") for d in dlls), dlls


WINDOWS_SYSTEM_DLLS = {"kernel32.dll", "msvcrt.dll", "ntdll.dll", "bcryptprimitives.dll",
                       "advapi32.dll", "ws2_32.dll", "userenv.dll", "bcrypt.dll", "ucrtbase.dll"}


@pytest.mark.parametrize("path", FMUS, ids=ids)
def test_fmpy_simulate_fmu_runs(path):
    h = step_of(path)
    result = simulate_fmu(str(path), stop_time=50 * h, output_interval=h)
    assert len(result) == 51
    assert result["time"][-1] == pytest.approx(50 * h)
    for name in result.dtype.names:
        assert np.all(np.isfinite(result[name].astype(float))), name


@pytest.mark.parametrize("path", FMUS, ids=ids)
def test_wrong_state_calls_return_error_without_crash(path, log_capture):
    r = Run(path, callbacks=log_capture.callbacks)
    h = step_of(path)
    with pytest.raises(FMICallException) as e:
        r.fmu.doStep(0.0, h)  # before initialization
    assert e.value.status == ERROR
    with pytest.raises(FMICallException):
        r.fmu.getReal(r.outputs[:1])  # getters need Initialization Mode
    with pytest.raises(FMICallException):
        r.fmu.exitInitializationMode()  # not entered yet
    assert "not allowed" in log_capture.text()
    # A refused call changes nothing: the instance still runs normally.
    r.init()
    before = r.steps(3, h)
    assert np.all(np.isfinite(before))
    with pytest.raises(FMICallException):
        r.fmu.enterInitializationMode()  # already past it
    fixed = [v for v in r.md.modelVariables
             if v.causality == "parameter" and v.variability == "fixed" and v.type == "Real"]
    if fixed:
        with pytest.raises(FMICallException):
            r.fmu.setReal([fixed[0].valueReference], [1.0])
        assert fixed[0].name in log_capture.text()
    inputs = [v for v in r.md.modelVariables if v.causality == "input" and v.type == "Real"]
    if inputs:
        with pytest.raises(FMICallException):
            r.fmu.setReal([inputs[0].valueReference], [math.nan])
        assert "not finite" in log_capture.text() and inputs[0].name in log_capture.text()
    r.free()


@pytest.mark.parametrize("path", FMUS, ids=ids)
def test_status_functions_follow_the_cs_state_table(path, log_capture):
    # FMI 2.0, 4.2.4: fmi2Get*Status only in stepComplete, stepInProgress, stepFailed, terminated.
    from fmpy.fmi2 import fmi2LastSuccessfulTime, fmi2Terminated
    r = Run(path, callbacks=log_capture.callbacks)
    h = step_of(path)
    r.fmu.setupExperiment(startTime=0.0)
    r.fmu.enterInitializationMode()
    with pytest.raises(FMICallException) as e:
        r.fmu.getRealStatus(fmi2LastSuccessfulTime)
    assert e.value.status == ERROR
    assert "fmi2GetRealStatus: not allowed in state Initialization Mode" in log_capture.text()
    r.fmu.exitInitializationMode()
    r.steps(2, h)
    assert r.fmu.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(2 * h, rel=1e-12)
    assert r.fmu.getBooleanStatus(fmi2Terminated) is False
    r.fmu.terminate()
    assert r.fmu.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(2 * h, rel=1e-12)
    r.fmu.freeInstance()


@pytest.mark.parametrize("path", FMUS, ids=ids)
def test_wrong_guid_gives_null(path, log_capture):
    with pytest.raises(Exception, match="Failed to instantiate"):
        Run(path, guid="{00000000-0000-0000-0000-000000000000}", callbacks=log_capture.callbacks)
    assert "does not match" in log_capture.text()


@pytest.mark.parametrize("path", FMUS, ids=ids)
def test_two_instances_in_two_threads_match_one(path):
    h = step_of(path)
    n = 40
    alone = Run(path, "alone").init()
    ref = alone.steps(n, h)
    alone.free()
    results = {}

    def worker(name):
        r = Run(path, name).init()
        results[name] = r.steps(n, h)
        r.free()

    threads = [threading.Thread(target=worker, args=(f"t{i}",)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for name, out in results.items():
        assert np.array_equal(out, ref), name


@pytest.mark.parametrize("path", FMUS, ids=ids)
def test_fmu_state_round_trips_bit_for_bit(path):
    h = step_of(path)
    r = Run(path).init()
    r.steps(10, h)
    t0 = r.t
    state = r.fmu.getFMUstate()
    data = r.fmu.serializeFMUstate(state)
    a = r.steps(10, h)
    r.fmu.setFMUstate(state)
    r.t = t0
    b = r.steps(10, h)
    restored = r.fmu.deSerializeFMUstate(data)
    r.fmu.setFMUstate(restored)
    r.t = t0
    c = r.steps(10, h)
    assert np.array_equal(a, b)
    assert np.array_equal(a, c)
    r.fmu.freeFMUstate(state)
    r.fmu.freeFMUstate(restored)
    r.free()


# --- Stepper only: a model with a known answer and failure modes --------------------------------

def stepper(fmu_test_dir):
    p = fmu_test_dir / "Stepper.fmu"
    if not p.exists():
        pytest.skip("Stepper.fmu not packed")
    return p


def test_stepper_matches_the_exact_solution(fmu_test_dir):
    # x(t) = x0 exp(-k t) for u = 0; the FMU integrates exactly, so only rounding remains.
    res = simulate_fmu(str(stepper(fmu_test_dir)), stop_time=1.0, output_interval=0.01,
                       start_values={"k": 2.0, "x0": 3.0})
    exact = 3.0 * np.exp(-2.0 * res["time"])
    assert np.max(np.abs(res["x"] - exact)) < 1e-12


def test_panic_becomes_error_with_a_log_line(fmu_test_dir, log_capture):
    r = Run(stepper(fmu_test_dir), callbacks=log_capture.callbacks, start={"panic_at": 0.05}).init()
    with pytest.raises(FMICallException) as e:
        r.steps(10, 0.01)
    assert e.value.status == ERROR
    assert "panicked" in log_capture.text() and "panic_at" in log_capture.text()
    # The instance is in the Error state: stepping and status queries are refused (FMI 2.0,
    # 4.2.4), getters still answer (for debugging), freeing is fine.
    with pytest.raises(FMICallException):
        r.fmu.doStep(r.t, 0.01)
    from fmpy.fmi2 import fmi2LastSuccessfulTime
    with pytest.raises(FMICallException):
        r.fmu.getRealStatus(fmi2LastSuccessfulTime)
    assert r.fmu.getReal([r.vr["panic_at"]]) == [0.05]
    r.fmu.freeInstance()


def test_model_error_is_reported(fmu_test_dir, log_capture):
    r = Run(stepper(fmu_test_dir), callbacks=log_capture.callbacks, start={"fail_at": 0.03}).init()
    with pytest.raises(FMICallException):
        r.steps(10, 0.01)
    assert "fail_at = 0.03 reached" in log_capture.text()
    r.fmu.freeInstance()


def test_a_model_that_ends_itself_stops_fmpy_at_its_time(fmu_test_dir):
    # end_at = 0.255 lies inside the step 0.25 -> 0.26: fmpy sees fmi2Discard, asks
    # fmi2Terminated (true) and fmi2LastSuccessfulTime, records that last row and stops.
    res = simulate_fmu(str(stepper(fmu_test_dir)), stop_time=1.0, output_interval=0.01,
                       start_values={"k": 2.0, "x0": 3.0, "end_at": 0.255})
    assert res["time"][-1] == pytest.approx(0.255, abs=1e-12)
    assert res["time"][-2] == pytest.approx(0.25, abs=1e-12)
    # The outputs are the state at the end (exact solution, rounding only).
    assert res["x"][-1] == pytest.approx(3.0 * math.exp(-2.0 * 0.255), rel=1e-12)


def test_after_the_end_only_terminate_reset_free_status_and_getters(fmu_test_dir, log_capture):
    from fmpy.fmi2 import fmi2LastSuccessfulTime, fmi2Terminated
    DISCARD = 2
    r = Run(stepper(fmu_test_dir), callbacks=log_capture.callbacks, start={"end_at": 0.035}).init()
    r.steps(3, 0.01)
    with pytest.raises(FMICallException) as e:
        r.fmu.doStep(r.t, 0.01)
    assert e.value.status == DISCARD
    assert "the simulation ended at t = 0.035 s: end_at = 0.035 reached" in log_capture.text()
    assert r.fmu.getBooleanStatus(fmi2Terminated) is True
    assert r.fmu.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(0.035, abs=1e-15)
    assert r.fmu.getReal([r.vr["time"]]) == [pytest.approx(0.035, abs=1e-15)]
    for refused in (lambda: r.fmu.doStep(0.035, 0.01), lambda: r.fmu.setReal([r.vr["u"]], [1.0])):
        with pytest.raises(FMICallException) as e:
            refused()
        assert e.value.status == ERROR
    assert "not allowed in state StepFailed" in log_capture.text()
    r.fmu.terminate()
    r.fmu.reset()
    r.init()
    assert r.fmu.getBooleanStatus(fmi2Terminated) is False
    r.fmu.freeInstance()


def test_a_step_past_the_stop_time_is_refused(fmu_test_dir, log_capture):
    r = Run(stepper(fmu_test_dir), callbacks=log_capture.callbacks)
    r.fmu.setupExperiment(startTime=0.0, stopTime=0.02)
    r.fmu.enterInitializationMode()
    r.fmu.exitInitializationMode()
    r.steps(2, 0.01)
    with pytest.raises(FMICallException) as e:
        r.fmu.doStep(r.t, 0.01)
    assert e.value.status == ERROR
    assert "goes past the stop time 0.02 s" in log_capture.text()
    r.free()


def test_percent_in_a_log_message_reaches_the_host_intact(fmu_test_dir, log_capture):
    r = Run(stepper(fmu_test_dir), callbacks=log_capture.callbacks, logging_on=True)
    message = "100% sure: %s %d %n %%"
    r.fmu.setString([r.vr["log_message"]], [message])
    r.init()
    r.steps(1, 0.01)
    assert (OK, "logEvents", message) in log_capture.messages
    r.free()


def test_debug_logging_categories(fmu_test_dir, log_capture):
    r = Run(stepper(fmu_test_dir), callbacks=log_capture.callbacks, logging_on=False)
    r.fmu.setString([r.vr["log_message"]], ["tick"])
    r.init()
    r.steps(1, 0.01)
    assert not any(m == "tick" for _, _, m in log_capture.messages)  # logEvents is off
    r.fmu.setDebugLogging(True, ["logEvents"])
    r.steps(1, 0.01)
    assert any(m == "tick" for _, _, m in log_capture.messages)
    with pytest.raises(FMICallException):
        r.fmu.setDebugLogging(True, ["logNonsense"])
    assert "unknown log category" in log_capture.text()
    r.free()


def test_strings_enumerations_booleans_and_reset(fmu_test_dir):
    r = Run(stepper(fmu_test_dir))
    r.fmu.setString([r.vr["label"]], ["wagon 120"])
    r.fmu.setInteger([r.vr["mode"]], [2])  # hold
    with pytest.raises(FMICallException):
        r.fmu.setInteger([r.vr["mode"]], [7])  # not an item
    r.init()
    assert r.fmu.getString([r.vr["label"]]) == [b"wagon 120"]
    x = r.steps(5, 0.1)
    assert r.fmu.getReal([r.vr["x"]]) == [1.0]  # held
    assert r.fmu.getInteger([r.vr["steps"]]) == [5]
    assert r.fmu.getBoolean([r.vr["x_positive"]]) == [True]
    r.fmu.reset()
    r.t = 0.0
    r.init()
    assert r.fmu.getString([r.vr["label"]]) == [b"stepper"]
    assert r.fmu.getInteger([r.vr["steps"]]) == [0]
    r.free()


# --- win64 under wine: the DLL loads and steps on a Windows host ---------------------------------

WINHOST = pathlib.Path(__file__).resolve().parents[1] / "fmus" / "winhost"


@pytest.fixture(scope="session")
def winhost(tmp_path_factory):
    """winhost.exe (a minimal C importer) built with mingw-w64, with a wine prefix of its own."""
    wine, gcc = shutil.which("wine"), shutil.which("x86_64-w64-mingw32-gcc")
    if not wine or not gcc:
        pytest.skip("wine or mingw-w64 not installed (tools/setup.sh installs both)")
    d = tmp_path_factory.mktemp("winhost")
    subprocess.run([gcc, "-O2", "-o", str(d / "winhost.exe"), str(WINHOST / "winhost.c")], check=True)
    # wine 8.0 lacks bcryptprimitives.dll (every Windows 10/11 has it): a stand-in beside the exe.
    subprocess.run([gcc, "-shared", "-O2", "-o", str(d / "bcryptprimitives.dll"),
                    str(WINHOST / "bcryptprimitives_stub.c"), "-ladvapi32"], check=True)
    env = dict(os.environ, WINEPREFIX=str(d / "prefix"), WINEDEBUG="-all")

    def run(fmu, h, n, sets=(), gets=()):
        md = read_model_description(str(fmu))
        unzipped = pathlib.Path(extract(str(fmu)))
        # wine maps the Linux root to drive Z: the FMU sees a Windows path and a file:///Z:/ URI.
        win = lambda p: "Z:" + str(p).replace("/", "\\")
        uri = "file:///Z:" + str(unzipped / "resources").replace(" ", "%20")
        dll = unzipped / "binaries" / "win64" / f"{md.coSimulation.modelIdentifier}.dll"
        args = [wine, str(d / "winhost.exe"), win(dll), md.guid, uri, repr(h), str(n)]
        for vr, v in sets:
            args += ["set", str(vr), repr(v)]
        for vr in gets:
            args += ["get", str(vr)]
        out = subprocess.run(args, env=env, capture_output=True, text=True, timeout=300)
        assert out.returncode == 0, out.stdout + out.stderr
        values = dict(line.split("=", 1) for line in out.stdout.splitlines() if "=" in line
                      and not line.startswith("log"))
        return {k: float(v) for k, v in values.items()}

    return run


def test_win64_stepper_runs_under_wine_with_the_exact_solution(fmu_test_dir, winhost):
    vr = {v.name: v.valueReference for v in read_model_description(str(stepper(fmu_test_dir))).modelVariables}
    got = winhost(stepper(fmu_test_dir), 0.01, 10, sets=[(vr["k"], 2.0), (vr["x0"], 3.0)], gets=[vr["x"]])
    assert got["t"] == pytest.approx(0.1, abs=1e-15)
    # x = 3 exp(-2 t), integrated exactly per step: only rounding (1e-15 relative) differs.
    assert got[f"vr{vr['x']}"] == pytest.approx(3.0 * math.exp(-0.2), rel=1e-13)


def test_win64_train_ltd_reads_its_resources_and_matches_linux(fmu_dir, winhost):
    path = fmu_dir / "TrainLTD.fmu"
    if not path.exists():
        pytest.skip("TrainLTD.fmu not packed")
    md = read_model_description(str(path))
    names = ["vehicle[1].v", "vehicle[120].s"]
    vrs = [next(v.valueReference for v in md.modelVariables if v.name == n) for n in names]
    h, n = 0.001, 200
    got = winhost(path, h, n, gets=vrs)
    res = simulate_fmu(str(path), stop_time=n * h, output_interval=h, output=names)
    assert res["time"][-1] == pytest.approx(n * h, abs=1e-12)
    for name, vr in zip(names, vrs):
        # Same code, other libm (msvcrt vs glibc): agreement to 1e-12 relative, not bit for bit.
        assert got[f"vr{vr}"] == pytest.approx(res[name][-1], rel=1e-12, abs=1e-12), name
