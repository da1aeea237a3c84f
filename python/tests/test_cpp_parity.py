"""The module against the `mbkin` command of the same build on the same model files: the same
numbers (to 1e-12; the CSV files carry 17 digits) and the same messages."""
import math
import os

import numpy as np
import pytest

import mbkin
from conftest import model, numbers, read_csv


@pytest.mark.parametrize("name,t1,dt", [("slider_crank.json", 1.0, 0.01), ("fourbar.json", 0.3, 1e-3),
                                        ("backhoe.json", 0.2, 1e-3), ("stewart.json", 0.1, 0.01)])
@pytest.mark.parametrize("policy", ["sparse", "eigen", "classical"])
def test_simulate_gives_the_commands_numbers(cli, tmp_path, name, t1, dt, policy):
    out = tmp_path / "run"
    p = cli("simulate", model(name), "--t1", t1, "--dt", dt, "--out", out, "--no-plots", "--policy", policy)
    assert p.returncode == 0, p.stderr
    header, rows = read_csv(out / "trajectory.csv")
    cpp = numbers(rows, 0)
    run = mbkin.load(model(name)).simulate(t1=t1, dt=dt, policy=policy)
    assert run.ok and len(run) == len(rows)
    n = run.q.shape[1]
    assert header[1:1 + n] == mbkin.load(model(name)).coordinate_names
    assert np.max(np.abs(run.times - cpp[:, 0])) <= 1e-12
    for k, a in enumerate((run.q, run.qd, run.qdd)):
        scale = max(1.0, np.max(np.abs(a)))
        assert np.max(np.abs(a - cpp[:, 1 + k * n:1 + (k + 1) * n])) <= 1e-12 * scale
    oh, orows = read_csv(out / "outputs.csv")
    assert oh[1:] == run.output_columns
    o = numbers(orows, 1)
    assert np.max(np.abs(run.outputs - o) / np.maximum(1.0, np.abs(o))) <= 1e-12


def test_a_failed_simulation_is_a_result_with_the_commands_message(cli, tmp_path):
    path = model("overreach.json")
    p = cli("simulate", path, "--t1", 1, "--dt", 0.01, "--out", tmp_path / "run", "--no-plots")
    assert p.returncode == 1
    run = mbkin.load(path).simulate(t1=1.0, dt=0.01)
    assert not run and not run.ok
    assert run.status in (mbkin.Status.NoConvergence, mbkin.Status.SingularJacobian, mbkin.Status.LockUp)
    assert run.message and f"mbkin simulate: {path}: {run.message}" in p.stderr
    assert f"hold the {len(run)} step(s) solved before it" in p.stderr
    assert 0.49 < run.failed_at < 0.52 and run.times[-1] < run.failed_at


@pytest.mark.parametrize("name,code", [("fourbar.json", 0), ("backhoe.json", 0), ("stewart.json", 0),
                                       ("toggle.json", 1)])
def test_check_says_what_the_command_says(cli, name, code):
    p = cli("check", model(name))
    assert p.returncode == code
    c = mbkin.load(model(name)).check()
    assert c.text == p.stdout
    assert bool(c) == (code == 0)
    for problem in c.problems:
        assert "mbkin check: " + problem in p.stderr


def test_check_of_a_redundant_model(cli):
    path = model("redundant_fourbar.json")
    with pytest.raises(mbkin.ModelFileError, match="not kinematically determined"):
        mbkin.load(path)
    c = mbkin.load(path, require_determined=False).check()
    p = cli("check", path)
    assert p.returncode == 2 and c.text == p.stdout and not c
    assert c.equations == 21 and c.coordinates == 18 and len(c.dependent) == 3
    assert all("mbkin check: " + x in p.stderr for x in c.problems)


def test_sweep_grid_gives_the_commands_poses(cli, tmp_path):
    path = model("backhoe.json")
    out = tmp_path / "sweep.csv"
    axes = {"boom cylinder": (1.5, 1.8, 3), "arm cylinder": (1.5, 1.9, 3), "bucket cylinder": (1.2, 1.4, 3)}
    args = []
    for k, (lo, hi, n) in axes.items():
        args += ["--grid", f"{k}={lo}:{hi}:{n}"]
    p = cli("sweep", path, *args, "--out", out, "--coordinates")
    assert p.returncode == 0, p.stderr
    header, rows = read_csv(out)
    # the command's grid values: lo + (hi - lo) k / (n - 1)
    values = {k: lo + (hi - lo) * np.arange(n) / (n - 1) for k, (lo, hi, n) in axes.items()}
    sw = mbkin.load(path).sweep(values, grid=True)
    assert len(sw) == len(rows) == 27 and sw.names == list(axes)
    assert np.array_equal(sw.values, numbers(rows, 1, 4))
    assert [r[4] for r in rows] == [str(mbkin.Status(s)) for s in sw.status]
    first_output = header.index("message") + 1
    o = numbers(rows, first_output, first_output + len(sw.output_columns))
    assert header[first_output:first_output + len(sw.output_columns)] == sw.output_columns
    assert np.max(np.abs(sw.outputs - o) / np.maximum(1.0, np.abs(o))) <= 1e-12
    q = numbers(rows, first_output + len(sw.output_columns))
    assert np.max(np.abs(sw.q - q)) <= 1e-12


def test_sweep_statuses_per_pose_as_the_command(cli, tmp_path):
    # the slider driven beyond its reach (l + r = 0.25 m): the poses past it fail, each with its status
    path = model("overreach.json")
    out = tmp_path / "sweep.csv"
    p = cli("sweep", path, "--grid", "slider drive=0.2:0.3:11", "--out", out)
    assert p.returncode == 1
    _, rows = read_csv(out)
    values = 0.2 + (0.3 - 0.2) * np.arange(11) / 10
    sw = mbkin.load(path).sweep({"slider drive": values}, grid=True)
    assert [r[2] for r in rows] == [str(mbkin.Status(s)) for s in sw.status]
    assert [r[5] for r in rows] == [sw.message(k) for k in range(len(sw))]
    assert sw.failed > 0 and sw.solved > 0
    assert np.all(sw.ok == (sw.values[:, 0] <= 0.25))  # l + r = 0.25 m: the toggle is the last pose reached
    assert np.all(np.isnan(sw.outputs[~sw.ok])) if sw.outputs.shape[1] else True
    counts = sw.counts()
    assert sum(counts.values()) == 11 and counts["success"] == sw.solved


def test_sweep_table_and_time(cli, tmp_path):
    # a table of poses (not a grid): as the command's --samples
    path = model("fourbar.json")
    table = tmp_path / "samples.csv"
    crank = np.array([0.1, 2.0, 4.0, 0.3])
    t = np.array([0.0, 0.5, 0.25, 1.0])
    table.write_text("crank drive,t\n" + "".join(f"{a!r},{b!r}\n" for a, b in zip(crank, t)))
    out = tmp_path / "sweep.csv"
    p = cli("sweep", path, "--samples", table, "--out", out, "--coordinates")
    # pose 2 lands on the crank driver's other root from the nominal pose (a table is not walked)
    assert p.returncode == 1 and "4 poses, 3 solved, 1 failed (1 no convergence)" in p.stdout
    header, rows = read_csv(out)
    sw = mbkin.load(path).sweep({"crank drive": crank, "t": t})
    assert np.array_equal(sw.times, t)
    assert [r[3] for r in rows] == [str(mbkin.Status(s)) for s in sw.status]
    assert [r[6] for r in rows] == [sw.message(k) for k in range(len(sw))]
    assert "other root of RotationDriver 'crank drive'" in sw.message(2)
    q = numbers(rows, len(header) - sw.q.shape[1])
    assert np.max(np.abs(sw.q - q)) <= 1e-12


def test_sweep_of_geometry_variants_as_the_command(cli, tmp_path):
    # the crank's length (the coupler ball's x on the crank) swept with the crank angle: a
    # geometry variant per pose, read by the loader as the file with that number changed
    path = model("fourbar.json")
    out = tmp_path / "sweep.csv"
    p = cli("sweep", path, "--grid", "/joints/1/si/0=0.045:0.055:3", "--grid", "crank drive=0:1:4", "--out", out,
            "--coordinates")
    assert p.returncode == 0, p.stdout + p.stderr
    header, rows = read_csv(out)
    sw = mbkin.load(path).sweep({"/joints/1/si/0": 0.045 + (0.055 - 0.045) * np.arange(3) / 2,
                                 "crank drive": 0 + (1 - 0) * np.arange(4) / 3}, grid=True)
    assert np.array_equal(sw.values, numbers(rows, 1, 3)) and sw.solved == 12
    q = numbers(rows, len(header) - sw.q.shape[1])
    assert np.max(np.abs(sw.q - q)) <= 1e-12
    # the ball sits on each variant's crank: |ball - crank pin| is the swept length
    ball = sw.output("coupler mid")  # present in every variant, evaluated on its own geometry
    assert ball.shape == (12, 3)
    r = np.hypot(sw.body("coupler")[:, 0], sw.body("coupler")[:, 1])
    assert np.max(np.abs(r - sw.values[:, 0])) < 1e-10


def test_a_geometry_variant_the_loader_refuses_is_a_pose_with_a_status():
    m = mbkin.load(model("fourbar.json"))
    sw = m.sweep({"/joints/2/hi/1": [1.0, 0.0]})  # the universal joint's axis: (0, 1, 0), then (0, 0, 0)
    assert sw.ok.tolist() == [True, False]
    assert sw.status[1] == int(mbkin.Status.InvalidInput)
    assert sw.message(1).startswith("the geometry variant is not a valid model: ")
    with pytest.raises(ValueError, match=r"the value at /joints/0/type is \"Revolute\", not a number"):
        m.sweep({"/joints/0/type": [0.0]})
    with pytest.raises(ValueError, match="the model file has no value at /joints/9/si/0"):
        m.sweep({"/joints/9/si/0": [0.0]})
