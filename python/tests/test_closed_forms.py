"""The shipped slider-crank and four-bar against their closed forms (independent of the solver)."""
import math

import numpy as np
import pytest

import mbkin
from conftest import model

R, L = 0.05, 0.2  # slider-crank: crank radius, rod length (models/slider_crank.json)


def slider_closed_form(theta):
    """The slider's travel x(theta) = r cos + sqrt(l^2 - r^2 sin^2) and its first and second
    derivatives in theta (the crank turns at 1 rad/s, so these are the rates in time too)."""
    c, s = np.cos(theta), np.sin(theta)
    w = np.sqrt(L * L - R * R * s * s)
    x = R * c + w
    dx = -R * s - R * R * s * c / w
    ddx = -R * c - R * R * (c * c - s * s) / w - R**4 * s * s * c * c / w**3
    return x, dx, ddx


def test_slider_crank_simulation_matches_the_closed_form():
    m = mbkin.load(model("slider_crank.json"))
    run = m.simulate(t1=2 * math.pi, dt=0.01)
    assert run.ok and run.status == mbkin.Status.Success and run.message == ""
    theta = 0.3 + run.times  # the driver's law: 0.3 rad + 1 rad/s t
    x, dx, ddx = slider_closed_form(theta)
    slider = run.body("slider")
    assert np.max(np.abs(slider[:, 0] - x)) < 1e-10
    assert np.max(np.abs(run.body("slider", "qd")[:, 0] - dx)) < 1e-9
    assert np.max(np.abs(run.body("slider", "qdd")[:, 0] - ddx)) < 1e-8
    # the named outputs: the slide along the guide, the crank angle (continuous past pi), the ball
    assert np.max(np.abs(run.output("slider travel") - x)) < 1e-10
    assert np.max(np.abs(run.output("slider travel", 1) - dx)) < 1e-9
    assert np.max(np.abs(run.output("crank angle") - theta)) < 1e-10
    assert np.max(np.abs(run.output("crank angle", 1) - 1.0)) < 1e-9
    ball = run.output("crank ball")
    assert ball.shape == (len(run), 3)
    assert np.max(np.abs(ball[:, 0] - R * np.cos(theta))) < 1e-10
    assert np.max(np.abs(ball[:, 1] - R * np.sin(theta))) < 1e-10
    assert np.max(np.abs(run.output("crank ball", 1)[:, 0] + R * np.sin(theta))) < 1e-9


def test_slider_crank_single_solve_and_sweep_match_the_closed_form():
    m = mbkin.load(model("slider_crank.json"))
    p = m.solve(t=1.0)
    x, dx, ddx = slider_closed_form(1.3)
    assert p.ok and abs(p.body("slider")[0] - x) < 1e-10
    assert abs(p.body("slider", "qd")[0] - dx) < 1e-9 and abs(p.body("slider", "qdd")[0] - ddx) < 1e-8
    assert abs(float(p.output("slider travel")) - x) < 1e-10
    # the crank angle swept as a driver value (its rates are zero, so the slider's are too)
    angles = np.linspace(0.0, 6.0, 61)
    sw = m.sweep({"crank drive": angles}, grid=True)
    assert sw.solved == 61 and sw.failed == 0
    assert np.all(sw.status == int(mbkin.Status.Success))
    x, _, _ = slider_closed_form(sw.values[:, 0])
    assert np.max(np.abs(sw.body("slider")[:, 0] - x)) < 1e-10
    assert np.max(np.abs(sw.body("slider", "qd"))) < 1e-12



@pytest.mark.parametrize("grid", [True, False])
def test_sweep_policies_give_the_same_poses(grid):
    """The sweep's CPU batch and walks with each linear-algebra policy: the dense and classical
    solvers are independent of the sparse LU, so the poses agree to 1e-12, and each is the closed
    form's."""
    m = mbkin.load(model("slider_crank.json"))
    if grid:  # a full turn, walked
        values = {"crank drive": np.linspace(0.3, 6.5, 25), "t": np.array([0.0, 0.5])}
    else:  # a table, each pose from the nominal one
        values = {"crank drive": np.linspace(-0.2, 0.9, 25), "t": np.linspace(0.0, 1.0, 25)}
    runs = {p: m.sweep(values, grid=grid, policy=p) for p in ("sparse", "eigen", "classical")}
    for p, sw in runs.items():
        assert sw.solved == len(sw) and sw.failed == 0, p
        x, _, _ = slider_closed_form(sw.values[:, 0])
        assert np.max(np.abs(sw.body("slider")[:, 0] - x)) < 1e-10, p
    for p in ("eigen", "classical"):
        for field in ("q", "qd", "qdd"):
            assert np.max(np.abs(getattr(runs[p], field) - getattr(runs["sparse"], field))) < 1e-12, (p, field)
    with pytest.raises(ValueError, match="unknown policy 'dense': sparse, eigen or classical"):
        m.sweep(values, grid=grid, policy="dense")


A, B, C, D = 0.05, 0.15, 0.09, 0.12  # four-bar: crank, coupler, rocker, ground link


def fourbar_closed_form(th2, w2):
    """The planar loop A-B-C-D of the four-bar in closed form: the coupler's and rocker's angles
    (C where the circles about B (radius b) and D (radius c) meet, on the assembly's branch) and
    their rates and second rates from the loop equation differentiated (Cramer's rule), for a
    crank turning at a constant rate w2."""
    bx, by = A * np.cos(th2), A * np.sin(th2)
    ex, ey = D - bx, -by  # B to D
    e = np.hypot(ex, ey)
    alpha = np.arccos((B * B + e * e - C * C) / (2 * B * e))  # the angle at B between BD and BC
    th3 = np.arctan2(ey, ex) + alpha  # the branch of models/fourbar.json's guess (C above BD)
    cx, cy = bx + B * np.cos(th3), by + B * np.sin(th3)
    th4 = np.arctan2(cy, cx - D)
    # a w2 (-s2, c2) + b w3 (-s3, c3) = c w4 (-s4, c4)
    s2, c2, s3, c3, s4, c4 = np.sin(th2), np.cos(th2), np.sin(th3), np.cos(th3), np.sin(th4), np.cos(th4)
    det = B * C * np.sin(th3 - th4)  # of [[-b s3, c s4], [b c3, -c c4]]
    rx, ry = A * w2 * s2, -A * w2 * c2
    w3 = (rx * (-C * c4) - C * s4 * ry) / det
    w4 = (-B * s3 * ry - B * c3 * rx) / det
    # second rates: b a3 (-s3, c3) - c a4 (-s4, c4) = a w2^2 (c2, s2) + b w3^2 (c3, s3) - c w4^2 (c4, s4)
    qx = A * w2**2 * c2 + B * w3**2 * c3 - C * w4**2 * c4
    qy = A * w2**2 * s2 + B * w3**2 * s3 - C * w4**2 * s4
    a3 = (qx * (-C * c4) - C * s4 * qy) / det
    a4 = (-B * s3 * qy - B * c3 * qx) / det
    return th3, th4, w3, w4, a3, a4


def wrapped(a):
    return np.angle(np.exp(1j * a))


def test_four_bar_simulation_matches_the_closed_form():
    m = mbkin.load(model("fourbar.json"))
    run = m.simulate(t1=0.7, dt=1e-3)  # more than one crank turn at 10 rad/s
    assert run.ok
    th2 = 0.5 + 10.0 * run.times
    th3, th4, w3, w4, a3, a4 = fourbar_closed_form(th2, 10.0)
    # Cardan 1-2-3 angles of planar links: the third is the link's angle in the plane
    assert np.max(np.abs(wrapped(run.body("coupler")[:, 5] - th3))) < 1e-9
    assert np.max(np.abs(wrapped(run.body("rocker")[:, 5] - th4))) < 1e-9
    assert np.max(np.abs(run.body("coupler", "qd")[:, 5] - w3)) < 1e-7
    assert np.max(np.abs(run.body("rocker", "qd")[:, 5] - w4)) < 1e-7
    assert np.max(np.abs(run.body("coupler", "qdd")[:, 5] - a3)) / np.max(np.abs(a3)) < 1e-8
    assert np.max(np.abs(run.body("rocker", "qdd")[:, 5] - a4)) / np.max(np.abs(a4)) < 1e-8
    # the coupler's length stays b; the links stay in their plane
    assert np.max(np.abs(run.output("coupler length") - B)) < 1e-10
    assert np.max(np.abs(run.q[:, 2::6])) < 1e-10


def test_sweep_on_the_opencl_device_gives_the_cpu_batchs_poses():
    """device="opencl": the device batch of `mbkin sweep --device opencl` (PoCL on the CPU where
    there is no GPU), against the CPU batch and the four-bar's closed form; skipped, saying why,
    where the module has no OpenCL or the machine no OpenCL device."""
    m = mbkin.load(model("fourbar.json"))
    values = {"crank drive": np.linspace(0.0, 6.2, 40), "t": np.array([0.0, 0.4])}
    with pytest.raises(ValueError, match="unknown device 'tpu': cpu or opencl"):
        m.sweep(values, grid=True, device="tpu")
    if not mbkin.has_opencl:
        with pytest.raises(mbkin.Error, match="device='opencl': this mbkin module was built without OpenCL"):
            m.sweep(values, grid=True, device="opencl")
        pytest.skip("this module is built without OpenCL: its error is checked, the device batch is not")
    cpu = m.sweep(values, grid=True)
    try:
        dev = m.sweep(values, grid=True, device="opencl")
    except mbkin.Error as e:
        if "no OpenCL" not in str(e):
            raise
        pytest.skip(f"no OpenCL device here: {e}")
    assert cpu.device == "cpu" and dev.device != "cpu"
    assert cpu.solved == len(cpu) == 80 and dev.solved == len(dev), dev.counts()
    assert np.array_equal(dev.values, cpu.values)
    for field in ("q", "qd", "qdd"):
        assert np.max(np.abs(getattr(dev, field) - getattr(cpu, field))) < 1e-10, field
    _, th4, _, _, _, _ = fourbar_closed_form(dev.values[:, 0], 0.0)
    assert np.max(np.abs(wrapped(dev.body("rocker")[:, 5] - th4))) < 1e-9
