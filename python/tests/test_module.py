"""The module's own contract: exceptions, statuses, arrays without copies, interrupts, import time."""
import _thread
import os
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import mbkin
from conftest import model


def test_exception_hierarchy_mirrors_the_library():
    assert issubclass(mbkin.ModelError, mbkin.Error) and issubclass(mbkin.ModelError, ValueError)
    assert issubclass(mbkin.ModelFileError, mbkin.ModelError)
    assert issubclass(mbkin.DomainError, mbkin.Error) and issubclass(mbkin.Error, RuntimeError)


def test_a_model_file_error_names_the_file_and_pointer(cli):
    path = model("invalid.json")
    with pytest.raises(ValueError) as e:
        mbkin.load(path)
    assert isinstance(e.value, mbkin.ModelFileError)
    assert e.value.pointer == "/drivers/0/law/f0" and e.value.file == path
    assert f"mbkin check: {e.value}" in cli("check", path).stderr  # the command's words


def test_a_syntax_error_names_line_and_column():
    with pytest.raises(mbkin.ModelFileError) as e:
        mbkin.parse('{\n  "bodies": [\n    }\n', source="broken.json")
    assert e.value.line == 3 and e.value.column > 0
    assert str(e.value).startswith(f"broken.json:3:{e.value.column}: syntax error")


def test_missing_file_and_unknown_names():
    with pytest.raises(mbkin.ModelFileError, match="cannot open the file"):
        mbkin.load("no-such-model.json")
    m = mbkin.load(model("fourbar.json"))
    run = m.simulate(t1=0.01, dt=0.01)
    with pytest.raises(mbkin.ModelError, match="no body named 'crnk'.*'crank'"):
        run.body("crnk")
    with pytest.raises(KeyError, match="no output named 'tip'"):
        run.output("tip")
    with pytest.raises(ValueError, match="no driver named 'crank drve'; the drivers are 'crank drive'"):
        m.sweep({"crank drve": [0.0, 1.0]})
    with pytest.raises(ValueError, match="'crank pin' is a joint"):
        m.sweep({"crank pin": [0.0]})
    with pytest.raises(ValueError, match="unknown policy 'dense'"):
        m.simulate(t1=1.0, dt=0.1, policy="dense")
    with pytest.raises(ValueError, match="have 1 entries and those of 'crank drive' 2"):
        m.sweep({"crank drive": [0.0, 1.0], "t": [0.0]})
    with pytest.raises(ValueError, match="1-D array of 18 numbers"):
        m.solve(guess=np.zeros(5))


def test_failed_analyses_are_results_not_exceptions():
    m = mbkin.load(model("fourbar.json"))
    bad = m.guess
    bad[0] = np.nan
    p = m.solve(guess=bad)
    assert not p and p.status == mbkin.Status.InvalidInput and "q" in p.message
    run = m.simulate(t1=1.0, dt=0.0)  # the library refuses the grid as a status
    assert not run and run.status == mbkin.Status.InvalidInput and "TimeGrid" in run.message and len(run) == 0
    run = m.simulate(t1=10.0, dt=1e-6, max_bytes=1e6)  # storage estimated before the run
    assert run.status == mbkin.Status.InvalidInput and "max_bytes" in run.message


def test_arrays_are_read_only_views_without_copies():
    m = mbkin.load(model("backhoe.json"))
    run = m.simulate(t1=0.05, dt=1e-3)
    q = run.q
    assert q.shape == (51, 66) and q.flags.c_contiguous and not q.flags.writeable
    assert q.__array_interface__["data"][0] == run.q.__array_interface__["data"][0]  # the same memory each time
    boom = run.body("boom")
    assert np.shares_memory(boom, q) and np.array_equal(boom, q[:, 0:6])
    arm = m.bodies.index("arm")
    assert np.array_equal(run.body("arm", "qd"), run.qd[:, 6 * arm:6 * arm + 6])
    tip = run.output("bucket tip")
    c = run.output_columns.index("bucket tip.x")
    assert np.shares_memory(tip, run.outputs) and np.array_equal(tip, run.outputs[:, c:c + 3])
    assert np.array_equal(run.output("bucket tip", 2), run.outputs[:, c + 6:c + 9])
    del run  # the views keep the run alive
    assert np.isfinite(boom).all() and boom.shape == (51, 6)
    with pytest.raises(ValueError):
        boom[0, 0] = 1.0
    sw = m.sweep({"bucket cylinder": np.linspace(1.2, 1.4, 5)})
    assert sw.status.dtype == np.uint8 and sw.iterations.dtype == np.int32
    assert np.shares_memory(sw.body("bucket"), sw.q)


def test_keyboard_interrupt_stops_a_long_simulation():
    m = mbkin.load(model("backhoe.json"))
    timer = threading.Timer(0.3, _thread.interrupt_main)
    start = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        m.simulate(t1=10.0, dt=2e-5)  # 500,001 steps, some 20 s of work
    timer.join()
    assert time.monotonic() - start < 5.0


def test_the_gil_is_released_while_solving():
    # a thread that counts while a simulation runs gets to count: the solve does not hold the GIL
    m = mbkin.load(model("backhoe.json"))
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(1)
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    time.sleep(0.01)
    before = len(ticks)
    start = time.monotonic()
    m.simulate(t1=10.0, dt=1e-3)  # some 0.1 s
    during = len(ticks) - before
    elapsed = time.monotonic() - start
    stop.set()
    t.join()
    # a held GIL would leave the thread one or two ticks (Python's switch interval is 5 ms)
    assert during > max(10, 0.05 * elapsed / 0.001), (during, elapsed)


def test_import_is_quick():
    env = dict(os.environ)
    code = "import time; t = time.perf_counter(); import mbkin; print(time.perf_counter() - t)"
    best = min(float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                                    check=True).stdout) for _ in range(3))
    assert best < 0.3


def test_the_worked_study_of_docs_python_md_runs(tmp_path):
    # examples/python/backhoe_study.py as docs/python.md runs it; the plot only where matplotlib is
    script = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "python", "backhoe_study.py")
    out = tmp_path / "study.png"
    p = subprocess.run([sys.executable, script, "--model", model("backhoe.json"), "--out", str(out)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert "1200 poses: {'success': 1200}" in p.stdout
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        assert "matplotlib is not installed" in p.stdout and not out.exists()
        pytest.skip("matplotlib is not installed: the study ran, its plot was not drawn")
    assert out.stat().st_size > 10000


def test_the_bucket_angle_does_not_depend_on_the_boom():
    # the bucket's angle to the arm is set by the bucket linkage alone: the same at every boom length
    m = mbkin.load(model("backhoe.json"))
    sw = m.sweep({"bucket cylinder": np.linspace(1.1, 1.5, 9), "boom cylinder": [1.55, 1.8]}, grid=True)
    assert sw.solved == 18
    a = sw.output("bucket angle")
    low, high = sw.values[:, 1] == 1.55, sw.values[:, 1] == 1.8
    order_low, order_high = np.argsort(sw.values[low, 0]), np.argsort(sw.values[high, 0])
    assert np.max(np.abs(a[low][order_low] - a[high][order_high])) < 1e-9
    assert np.ptp(a) > 1.0  # and the bucket cylinder does turn it (70 degrees over the stroke)


def test_inputs_a_user_can_build_give_statuses_or_python_errors():
    m = mbkin.load(model("fourbar.json"))
    assert m.solve(t=float("nan")).status == mbkin.Status.InvalidInput
    for t1, dt in ((float("nan"), 0.1), (1.0, float("inf")), (1e300, 1e-300)):
        run = m.simulate(t1=t1, dt=dt)
        assert run.status == mbkin.Status.InvalidInput and "TimeGrid" in run.message and len(run) == 0
    with pytest.raises(ValueError, match="must be a 1-D array"):
        m.sweep({"crank drive": np.zeros((2, 2))})
    with pytest.raises(ValueError, match="are empty"):
        m.sweep({"crank drive": []})
    with pytest.raises(ValueError, match="must be finite"):
        m.sweep({"crank drive": [np.nan]})
    with pytest.raises(TypeError, match="keyed by names"):
        m.sweep({3: [1.0]})
    with pytest.raises(ValueError, match=r"would keep about .* more than max_bytes"):
        m.sweep({"crank drive": np.zeros(10), "t": np.zeros(10_000_000)}, grid=True)  # 1e8 poses, ~40 GB
    b = mbkin.ModelBuilder("x")
    with pytest.raises(TypeError, match="cannot write"):
        b.body("a", angles={1, 2})
    with pytest.raises(ValueError, match="numbers must be finite"):
        b.body("a", angles=[float("nan"), 0, 0])


def test_keyboard_interrupt_stops_a_long_sweep_between_chunks():
    m = mbkin.load(model("fourbar.json"))
    timer = threading.Timer(0.2, _thread.interrupt_main)
    start = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        m.sweep({"crank drive": np.linspace(0.0, 6.0, 4 * 65536)}, grid=True)  # 4 chunks, some 14 s uninterrupted
    timer.join()
    assert time.monotonic() - start < 5.0
