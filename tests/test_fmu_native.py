"""The FootProsthesis FMU under a small C master (tests/fmu_master/master.c, compiled here
with the system compiler) started from an empty environment (env -i): a stance against
the direct FootModel run, 20 clean runs, FMI status codes, FMU state save/restore,
resource URI forms and a worker that dies. Short stances only."""

import os
import re
import shutil
import signal
import subprocess
import sys
import time
import zipfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from footenv.fmu.interface import BY_NAME
from footenv.model import FootModel
from footenv.protocols.replay import DEFAULT_BODY_WEIGHT_N, pylon_load_N
from footenv.stance import load_stance

COMPILER = shutil.which(os.environ.get("CC") or "gcc") or shutil.which("cc")
if COMPILER is None:
    pytest.skip("no C compiler (gcc or cc): neither the FMU's library nor the C master can be built",
                allow_module_level=True)

MASTER_SOURCE = Path(__file__).parent / "fmu_master" / "master.c"
OUTPUTS = ("grf_vertical", "grf_horizontal", "cop_x", "deflection_back", "deflection_mid", "deflection_front",
           "pylon_moment", "ankle_x", "ankle_y")
OK, WARNING, DISCARD, ERROR, FATAL = range(5)
VR = {name: var.vr for name, var in BY_NAME.items()}
STEP_S = 0.01


@pytest.fixture(scope="module")
def fmu(tmp_path_factory):
    """The built FMU, unpacked into a folder whose name has a space; its library, GUID and folder."""
    from footenv.fmu.build import build_fmu
    base = tmp_path_factory.mktemp("native")
    path = build_fmu(base / "FootProsthesis.fmu")
    folder = base / "unpacked foot"
    zipfile.ZipFile(path).extractall(folder)
    guid = re.search(r'guid="([^"]+)"', (folder / "modelDescription.xml").read_text()).group(1)
    return {"library": folder / "binaries" / "linux64" / "FootProsthesis.so", "guid": guid, "folder": folder}


@pytest.fixture(scope="module")
def master(tmp_path_factory):
    exe = tmp_path_factory.mktemp("master") / "master"
    subprocess.run([COMPILER, "-std=gnu11", "-O2", "-Wall", "-Wextra", "-Werror", "-o", str(exe),
                    str(MASTER_SOURCE), "-ldl"], check=True, capture_output=True, text=True)
    return exe


def run_master(master, fmu, script, env=None, timeout=120):
    """Run a script through the C master from an empty environment (env -i)."""
    return subprocess.run(["env", "-i"] + [f"{k}={v}" for k, v in (env or {}).items()]
                          + [str(master), str(fmu["library"]), fmu["guid"]],
                          input=script, capture_output=True, text=True, timeout=timeout)


def uri(folder: Path) -> str:
    return (folder / "resources").as_uri()


def transcript(stdout):
    """[(reply, log lines printed during that call)], one per script line."""
    calls, logs = [], []
    for line in stdout.splitlines():
        if line.startswith("log "):
            logs.append(line)
        else:
            calls.append((line, logs))
            logs = []
    return calls


def replies(stdout, command):
    return [line.split()[1:] for line in stdout.splitlines() if line.split()[0] == command]


def stance_script(fmu, n_steps, logging=0, extra=""):
    """Instantiate, initialise and drive the FMU over the reference stance's first n_steps
    steps (loads and pylon angle held over each step), reading the outputs after each."""
    stance = load_stance()
    lines = [f"inst foot {uri(fmu['folder'])} {logging}", "setup 0", "enter",
             f"setr 1 {VR['pylon_angle']} {stance.interpolate(0.0)['pylon_angle_rad']!r}", "exit"]
    outputs = " ".join(str(VR[n]) for n in OUTPUTS)
    for k in range(n_steps):
        t = k * STEP_S
        fx, fy = pylon_load_N(stance, t, DEFAULT_BODY_WEIGHT_N)
        angle = stance.interpolate(t)["pylon_angle_rad"]
        lines += [f"setr 3 {VR['pylon_angle']} {VR['vertical_load']} {VR['horizontal_load']} "
                  f"{angle!r} {-fy!r} {-fx!r}", f"step {t!r} {STEP_S!r}", f"getr {len(OUTPUTS)} {outputs}"]
    lines += [extra, "term", "free"]
    return "\n".join(lines) + "\n"


def direct_stance(n_steps):
    stance = load_stance()
    model = FootModel("variflex", pylon="servo")
    model.place(stance.interpolate(0.0)["pylon_angle_rad"])
    rows = []
    for k in range(n_steps):
        t = k * STEP_S
        model.set_pylon_angle(stance.interpolate(t)["pylon_angle_rad"])
        model.set_pylon_force(pylon_load_N(stance, t, DEFAULT_BODY_WEIGHT_N))
        s = model.step(STEP_S)
        rows.append([s.grf_vertical_N, s.grf_horizontal_N, s.cop_x_m if s.cop_x_m is not None else s.ankle_m[0],
                     s.deflection_m["back"], s.deflection_m["mid"], s.deflection_m["front"], s.pylon_moment_Nm,
                     s.ankle_m[0], s.ankle_m[1]])
    return np.array(rows)


def test_stance_from_an_empty_environment_matches_the_direct_model(master, fmu):
    """env -i and nothing else: the library starts its worker with the recorded interpreter,
    the stance gives the direct FootModel run's numbers, and the master exits with 0."""
    n = 15
    run = run_master(master, fmu, stance_script(fmu, n))
    assert run.returncode == 0, run.stdout + run.stderr
    steps = replies(run.stdout, "step")
    assert steps == [["0"]] * n, run.stdout
    got = np.array([[float(x) for x in r[1:]] for r in replies(run.stdout, "getr")])
    direct = direct_stance(n)
    relative = np.abs(got - direct) / np.maximum(np.abs(direct).max(axis=0), 1e-300)
    assert relative.max() <= 1e-9, relative.max(axis=0)
    assert got[-1, 0] > 100.0                        # the foot is loaded: vertical GRF
    assert run.stderr == ""


@pytest.mark.slow
def test_twenty_runs_of_the_c_master_all_exit_cleanly(master, fmu):
    """Instantiate, a short stance, terminate, free, process exit: 20 runs, all rc 0, all alike."""
    script = stance_script(fmu, 3)
    with ThreadPoolExecutor(max_workers=2) as pool:
        runs = list(pool.map(lambda _: run_master(master, fmu, script), range(20)))
    assert [run.returncode for run in runs] == [0] * 20, [run.stderr for run in runs if run.returncode]
    assert len({run.stdout for run in runs}) == 1
    assert "getr 0" in runs[0].stdout and not any(run.stderr for run in runs)


# (script line, expected status, words the message must contain); one instance throughout
ERROR_CASES = [
    (f"setr 1 {VR['vertical_load']} nan", ERROR, ("vertical_load = nan", "not taken")),
    (f"setr 1 {VR['pylon_angle']} inf", ERROR, ("pylon_angle = inf",)),
    (f"setr 1 999 1.0", ERROR, ("unknown value reference 999",)),
    (f"setr 1 {VR['grf_vertical']} 1.0", ERROR, ("grf_vertical is an output",)),
    (f"setr 1 {VR['young_modulus']} 3e10", ERROR, ("young_modulus is fixed",)),
    (f"setb 1 {VR['in_contact']} 1", ERROR, ("in_contact is an output",)),
    (f"geti 1 {VR['pylon_angle']}", ERROR, ("unknown value reference",)),
    (f"step 0.5 {STEP_S}", ERROR, ("steps only forward",)),
    ("step 0 -0.01", ERROR, ("communicationStepSize = -0.01",)),
    ("step 0 nan", ERROR, ("communicationStepSize = nan",)),
    ("step 0 1e300", ERROR, ("substeps", "split it into shorter steps")),
    ("setup 1", ERROR, ("not allowed in the step state",)),
    ("enter", ERROR, ("not allowed in the step state",)),
    ("restore 5", ERROR, ("not an FMU state",)),
]


def test_bad_calls_are_errors_with_messages_and_the_instance_goes_on(master, fmu):
    """Each bad call returns fmi2Error (not fmi2Fatal) with a message; afterwards the same
    instance still steps, then terminates and frees."""
    lines = [f"inst foot {uri(fmu['folder'])} 0", "setup 0", "enter", "exit"]
    for line, _, _ in ERROR_CASES:
        lines += [line, f"step 0 {STEP_S}", "reset", "setup 0", "enter", "exit"]
    lines += [f"setr 1 {VR['vertical_load']} 500", f"step 0 {STEP_S}", f"getb 1 {VR['in_contact']}", "term", "free"]
    run = run_master(master, fmu, "\n".join(lines) + "\n")
    assert run.returncode == 0, run.stderr
    calls = transcript(run.stdout)
    assert len(calls) == len(lines)
    for k, (line, status, words) in enumerate(ERROR_CASES):
        at = 4 + 6 * k
        reply, logs = calls[at]
        assert reply.split()[1] == str(status), (line, reply)
        assert len(logs) == 1 and logs[0].startswith(f"log {status} logStatusError"), (line, logs)
        assert all(word in logs[0] for word in words), (line, logs)
        assert logs[0].split(" ", 3)[3] not in run.stderr     # printed once, by the master's logger
        assert calls[at + 1] == ("step 0", []), (line, calls[at + 1])    # the instance goes on
    assert replies(run.stdout, "getb")[-1] == ["0", "1"]


def test_state_saved_and_restored_repeats_the_run_bit_for_bit(master, fmu, tmp_path):
    """Save at t = 50 ms, run on 50 ms, restore, run again: bit-identical outputs; the
    serialised state, deserialised and restored in a fresh instance, gives them too."""
    state_file = tmp_path / "state.bin"
    stance = load_stance()
    outputs = " ".join(str(VR[n]) for n in OUTPUTS)

    def steps(first, last):
        lines = []
        for k in range(first, last):
            t = k * STEP_S
            fx, fy = pylon_load_N(stance, t, DEFAULT_BODY_WEIGHT_N)
            angle = stance.interpolate(t)["pylon_angle_rad"]
            lines += [f"setr 3 {VR['pylon_angle']} {VR['vertical_load']} {VR['horizontal_load']} "
                      f"{angle!r} {-fy!r} {-fx!r}", f"step {t!r} {STEP_S!r}", f"getr {len(OUTPUTS)} {outputs}",
                      f"getb 1 {VR['in_contact']}"]
        return lines

    lines = [f"inst a {uri(fmu['folder'])} 0", "setup 0", "enter",
             f"setr 1 {VR['pylon_angle']} {stance.interpolate(0.0)['pylon_angle_rad']!r}", "exit"]
    lines += steps(0, 5) + ["save 0", f"serialize 0 {state_file}", "# first"] + steps(5, 10)
    lines += ["restore 0", "# again"] + steps(5, 10)
    lines += [f"inst b {uri(fmu['folder'])} 0", f"deserialize {state_file} 1", "restore 1", "lasttime",
              "# fresh"] + steps(5, 10)
    lines += ["freestate 1", "use 0", "freestate 0"]
    run = run_master(master, fmu, "\n".join(lines) + "\n")
    assert run.returncode == 0, run.stderr
    text = run.stdout
    first = text.split("serialize")[1].split("restore 0")[0]
    again = text.split("restore 0")[1].split("inst ok")[0]
    fresh = text.split("lasttime")[1].split("freestate")[0]
    values = lambda part: [l for l in part.splitlines() if l.startswith(("getr", "getb", "step"))]
    assert len(values(first)) == 15 and values(first) == values(again) == values(fresh)
    assert all(l.split()[1] == "0" for l in values(first))
    (status, last_time), = replies(text, "lasttime")
    assert status == "0" and float(last_time) == pytest.approx(5 * STEP_S, abs=1e-12)
    assert replies(text, "serialize")[0][0] == "0" and state_file.stat().st_size > 100
    assert all(r == ["0"] for r in replies(text, "restore") + replies(text, "deserialize"))


URI_FORMS = ["file:/{p}", "file:///{p}", "file://localhost/{p}", "file:/{p}/", "file:///{p}/",
             "file://localhost/{p}/", "file:///{q}", "file:///{q}/", "file://localhost/{q}", "file:/{q}"]


@pytest.mark.slow
def test_resource_uri_forms(master, fmu):
    """RFC 8089 local forms, with and without a trailing slash, with the folder's space
    written as a space ({p}) or as %20 ({q}): each instantiates, initialises and steps."""
    path = str(fmu["folder"] / "resources").lstrip("/")

    def attempt(form):
        location = form.format(p=path, q=path.replace(" ", "%20"))
        return run_master(master, fmu, f"inst foot {location} 0\nsetup 0\nenter\nexit\nstep 0 0.001\nfree\n")

    with ThreadPoolExecutor(max_workers=2) as pool:
        runs = dict(zip(URI_FORMS, pool.map(attempt, URI_FORMS)))
    for form, run in runs.items():
        assert run.returncode == 0 and run.stdout.splitlines()[:5] == \
            ["inst ok", "setup 0", "enter 0", "exit 0", "step 0"], (form, run.stdout + run.stderr)


@pytest.mark.parametrize("location, words", [
    ("http://example.org/r", "not absolute"),
    ("file://otherhost/tmp/r", "host is not empty or localhost"),
    ("file:///no/such/folder", "has no footprosthesis_worker.py"),
])
def test_bad_resource_uri_fails_instantiation_with_a_message(master, fmu, location, words):
    run = run_master(master, fmu, f"inst foot {location} 0\n")
    assert run.returncode == 0 and "inst null" in run.stdout
    assert words in run.stdout and words not in run.stderr     # once, through the master's logger


def test_a_worker_that_dies_makes_the_instance_fatal_but_not_the_master(master, fmu):
    """Kill the worker mid-run: the next call is fmi2Fatal with a message, freeing the
    instance is safe, and the master exits with 0."""
    proc = subprocess.Popen(["env", "-i", str(master), str(fmu["library"]), fmu["guid"]], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    proc.stdin.write(f"inst foot {uri(fmu['folder'])} 1\nsetup 0\nenter\nexit\n")
    proc.stdin.flush()
    started = proc.stdout.readline()
    pid = int(re.search(r"Python worker (\d+) started", started).group(1))
    assert proc.stdout.readline().strip() == "inst ok"
    os.kill(pid, signal.SIGKILL)
    out, err = proc.communicate(f"step 0 {STEP_S}\ngetr 1 {VR['grf_vertical']}\nterm\nfree\n", timeout=60)
    assert proc.returncode == 0, err
    assert "step 4" in out and "getr 4" in out and "term 4" in out
    assert "killed by signal 9" in out


@pytest.mark.slow
def test_a_stopped_worker_makes_do_step_fatal_within_worker_timeout(master, fmu):
    """SIGSTOP the worker of an instance with worker_timeout = 5 s (long enough for the model's
    build on a loaded machine): fmi2DoStep returns fmi2Fatal after 5 s (within 1 s more), with a message naming the timeout and how to raise it; the
    instance can be freed and the master exits with 0."""
    proc = subprocess.Popen(["env", "-i", str(master), str(fmu["library"]), fmu["guid"]], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    proc.stdin.write(f"inst foot {uri(fmu['folder'])} 1\nsetup 0\nenter\nsetr 1 {VR['worker_timeout']} 5\nexit\n")
    proc.stdin.flush()
    pid = int(re.search(r"Python worker (\d+) started", proc.stdout.readline()).group(1))
    assert [proc.stdout.readline().strip() for _ in range(5)] == ["inst ok", "setup 0", "enter 0", "setr 0", "exit 0"]
    os.kill(pid, signal.SIGSTOP)
    started = time.monotonic()
    proc.stdin.write(f"step 0 {STEP_S}\n")
    proc.stdin.flush()
    fatal = proc.stdout.readline()
    assert proc.stdout.readline().strip() == "step 4"
    waited = time.monotonic() - started
    out, err = proc.communicate("term\nfree\n", timeout=60)
    assert proc.returncode == 0 and "term 4" in out, err
    assert 5.0 <= waited < 6.0, waited
    assert fatal.startswith("log 4 logStatusFatal") and "no reply to fmi2DoStep within worker_timeout = 5 s" in fatal
    assert "raise the parameter worker_timeout or its default $FOOTENV_FMU_TIMEOUT_S" in fatal
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)                              # killed and reaped


def test_timeout_environment_variable_sets_the_default_and_a_bad_one_is_refused(master, fmu):
    script = f"inst foot {uri(fmu['folder'])} 0\ngetr 1 {VR['worker_timeout']}\nreset\ngetr 1 {VR['worker_timeout']}\nfree\n"
    run = run_master(master, fmu, script, env={"FOOTENV_FMU_TIMEOUT_S": "2.5"})
    assert replies(run.stdout, "getr") == [["0", "2.5"], ["0", "2.5"]], run.stdout + run.stderr
    for bad in ("0", "-1", "soon"):
        run = run_master(master, fmu, f"inst foot {uri(fmu['folder'])} 0\n", env={"FOOTENV_FMU_TIMEOUT_S": bad})
        assert run.returncode == 0 and "inst null" in run.stdout, run.stdout
        assert f"$FOOTENV_FMU_TIMEOUT_S = '{bad}': expected a finite number of seconds > 0" in run.stdout


def test_an_error_with_logging_off_is_printed_once(master, fmu):
    """Logging off: the error goes to the master's logger, once, and not also to stderr."""
    script = (f"inst foot {uri(fmu['folder'])} 0\nsetup 0\nenter\nexit\n"
              f"setr 1 {VR['vertical_load']} nan\nterm\nfree\n")
    run = run_master(master, fmu, script)
    assert run.returncode == 0, run.stderr
    assert (run.stdout + run.stderr).count("vertical_load = nan") == 1, run.stdout + run.stderr
    assert "log 3 logStatusError fmi2SetReal: input vertical_load = nan" in run.stdout


def test_unknown_guid_and_missing_interpreter_fail_with_messages(master, fmu):
    wrong = dict(fmu, guid="{00000000-0000-0000-0000-000000000000}")
    run = run_master(master, wrong, f"inst foot {uri(fmu['folder'])} 0\n")
    assert "inst null" in run.stdout and "is not this FMU's" in run.stdout
    run = run_master(master, fmu, f"inst foot {uri(fmu['folder'])} 0\n",
                     env={"FOOTENV_FMU_PYTHON": "/no/such/python"})
    assert "inst null" in run.stdout and run.returncode == 0
    assert "cannot start the Python interpreter /no/such/python" in run.stdout
    assert "/no/such/python" not in run.stderr


def _lowerlimb_example():
    """examples/lowerlimb/lowerlimb.py as a module (it needs FMPy)."""
    pytest.importorskip("fmpy")
    import importlib.util
    spec = importlib.util.spec_from_file_location(
        "lowerlimb_example", Path(__file__).resolve().parents[1] / "examples" / "lowerlimb" / "lowerlimb.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    return example


@pytest.mark.slow
def test_lower_limb_cosimulation_with_fmpy_and_the_c_master(tmp_path):
    """examples/lowerlimb: the foot FMU under the stance-body FMU. The C master (from
    env -i) and FMPy give the same run; the foot's GRF carries the body's leg load
    (impulse balance over the run, the foot's own weight included); the body vaults
    forward over the foot (shank angle falls) while the COP moves toward the toe."""
    example = _lowerlimb_example()
    foot_fmu, body_fmu = example.build_fmus(tmp_path)
    from fmpy.validation import validate_fmu
    assert validate_fmu(str(body_fmu)) == []
    run = example.cosimulate_fmpy(foot_fmu, body_fmu, duration_s=0.15, step_s=0.005)
    c_run = example.cosimulate_c(foot_fmu, body_fmu, duration_s=0.15, step_s=0.005, workdir=tmp_path)
    assert c_run["returncode"] == 0 and len(run["time_s"]) == 31
    for name in example.COLUMNS:
        assert np.array_equal(run[name], c_run[name]), name
    t, h = run["time_s"], 0.005
    # GRF impulse = leg-load impulse + foot weight x time (the foot's momentum is small)
    foot_weight = FootModel("variflex", pylon="servo").total_mass_kg * 9.81
    grf_impulse = np.sum(run["grf_vertical_N"][1:]) * h
    load_impulse = np.sum(run["vertical_load_N"][:-1]) * h + foot_weight * t[-1]
    assert grf_impulse == pytest.approx(load_impulse, rel=0.1)
    assert run["vertical_load_N"][-1] > 0.5 * 9.81 * 80.0      # the body is on the leg
    assert run["pylon_angle_rad"][-1] < run["pylon_angle_rad"][0] - np.radians(3.0)
    contact = run["in_contact"]
    assert run["cop_x_m"][contact][-1] > run["cop_x_m"][contact][0] + 0.03
    assert example.plot(run, tmp_path / "lowerlimb.png").stat().st_size > 10_000


@pytest.mark.slow
def test_the_lower_limb_ripple_needs_the_laminate_loss_and_a_compliant_sole(tmp_path):
    """The whole coupled stance, both masters: the thesis' lossless bare foot (FMU parameters
    hysteresis = 0, sole_layer = none) ripples by more than 10 % of its peak (the pylon-on-foot
    mode fed by the coupling loop); the default foot (hysteresis 0.1 and the mounts) below 5 %,
    with the C master's run equal to FMPy's, to take-off within the example's 0.8 s (0.755 s
    measured: the shell's dashpots keep the foot on the ground at the top of the first bounce)."""
    example = _lowerlimb_example()
    foot_fmu, body_fmu = example.build_fmus(tmp_path)
    bare = example.cosimulate_fmpy(foot_fmu, body_fmu, hysteresis=0.0, sole_layer="none")
    rms, peak = example.ripple(bare)
    assert rms > 0.10 * peak
    run = example.cosimulate_fmpy(foot_fmu, body_fmu)
    c_run = example.cosimulate_c(foot_fmu, body_fmu, workdir=tmp_path)
    for name in example.COLUMNS:
        assert np.array_equal(run[name], c_run[name]), name
    rms, peak = example.ripple(run)
    assert rms < 0.05 * peak
    assert run["leg_force_N"][-1] == 0.0 and run["time_s"][-1] < 0.8       # a whole stance, to take-off


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed")
def test_no_memory_error_and_no_leak_in_the_master_under_valgrind(master, fmu, tmp_path):
    """The library in the master's process, checked by valgrind over a run with errors,
    strings, states (saved, restored, serialised, deserialised) and a clean end: no
    invalid access, nothing lost, nothing left at exit."""
    state = tmp_path / "state.bin"
    script = "\n".join([
        f"inst foot {uri(fmu['folder'])} 0", "setup 0", "enter", f"setr 1 {VR['pylon_angle']} 0.2", "exit",
        f"setr 3 {VR['pylon_angle']} {VR['vertical_load']} {VR['horizontal_load']} 0.2 700 0",
        f"step 0 {STEP_S}", "save 0", f"step {STEP_S} {STEP_S}", "restore 0", f"setr 1 {VR['vertical_load']} nan",
        f"gets {VR['design']}", f"getr 2 {VR['grf_vertical']} {VR['cop_x']}", f"serialize 0 {state}",
        f"deserialize {state} 1", "restore 1", "save 2", "term", "free"]) + "\n"
    run = subprocess.run(["env", "-i", shutil.which("valgrind"), "--leak-check=full",
                          "--errors-for-leak-kinds=definite,indirect", "--error-exitcode=9",
                          str(master), str(fmu["library"]), fmu["guid"]],
                         input=script, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    assert "ERROR SUMMARY: 0 errors" in run.stderr and "in use at exit: 0 bytes" in run.stderr
    assert replies(run.stdout, "restore") == [["0"], ["0"]]


def test_two_instances_in_one_master_do_not_interfere(master, fmu):
    """Two instances, stepped in turn with different loads: each gives the direct model's
    run for its own load."""
    lines = [f"inst a {uri(fmu['folder'])} 0", f"inst b {uri(fmu['folder'])} 0"]
    for k in (0, 1):
        lines += [f"use {k}", "setup 0", "enter", f"setr 1 {VR['pylon_angle']} 0.2", "exit"]
    for step in range(4):
        for k, load in ((0, 400.0), (1, 800.0)):
            lines += [f"use {k}", f"setr 3 {VR['pylon_angle']} {VR['vertical_load']} {VR['horizontal_load']} "
                      f"0.2 {load} 0", f"step {step * STEP_S!r} {STEP_S}", f"getr 1 {VR['grf_vertical']}"]
    run = run_master(master, fmu, "\n".join(lines + ["use 0", "free", "use 1", "free"]) + "\n")
    assert run.returncode == 0, run.stderr
    grf = [float(r[1]) for r in replies(run.stdout, "getr")]
    for k, load in ((0, 400.0), (1, 800.0)):
        model = FootModel("variflex", pylon="servo")
        model.place(0.2)
        direct = []
        for _ in range(4):
            model.set_pylon_angle(0.2)
            model.set_pylon_force((0.0, -load))
            direct.append(model.step(STEP_S).grf_vertical_N)
        assert grf[k::2] == pytest.approx(direct, rel=1e-9, abs=1e-9), k
        # each carried its own load: the foot rings on the ground (one step's GRF is anywhere in
        # its swing), but over the 40 ms the mean GRF balances the load to within a quarter
        assert 0.8 < np.mean(grf[k::2]) / load < 1.25, (k, grf[k::2])
