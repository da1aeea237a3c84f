"""Models built with Python calls (ModelBuilder), and Python callables as time functions."""
import numpy as np
import pytest

import mbkin
from conftest import model


def slider_crank(law):
    """models/slider_crank.json, call by call; the crank driver's law given."""
    b = mbkin.ModelBuilder("slider-crank")
    b.body("crank", euler="Cardan123", position=[0, 0, 0], angles=[0, 0, 0.3])
    b.body("rod", euler="Cardan123", position=[0.048, 0.015, 0], angles=np.array([0, 0, -0.07]))
    b.body("slider", euler="Cardan123", position=[0.25, 0, 0], angles=[0, 0, 0])
    b.joint("Revolute", "crank pin", i="ground", j="crank", si=[0, 0, 0], sj=[0, 0, 0], hi=[0, 0, 1], hj=[0, 0, 1])
    b.joint("Spherical", "crank ball", i="crank", j="rod", si=[0.05, 0, 0], sj=[0, 0, 0])
    b.joint("Universal", "rod cross", i="rod", j="slider", si=[0.2, 0, 0], sj=[0, 0, 0], hi=[0, 1, 0], hj=[0, 0, 1])
    b.joint("Translational", "slider guide", i="ground", j="slider", si=[0, 0, 0], sj=[0, 0, 0], hi=[1, 0, 0],
            hj=[1, 0, 0])
    b.driver("RotationDriver", "crank drive", i="ground", j="crank", hi=[0, 0, 1], hj=[0, 0, 1], law=law)
    b.output("crank angle", "angle", joint="crank drive")
    b.output("slider travel", "slide", joint="slider guide")
    b.output("crank ball", "point", body="crank", point=[0.05, 0, 0])
    b.output("rod angle", "angle", i="ground", j="rod", hi=[0, 0, 1], fi=[1, 0, 0], fj=[1, 0, 0])
    return b


def test_a_built_model_is_the_files_model():
    built = slider_crank({"type": "linear", "f0": 0.3, "rate": 1.0}).build()
    file = mbkin.load(model("slider_crank.json"))
    assert built.bodies == file.bodies and built.constraints == file.constraints and built.outputs == file.outputs
    a, b = built.simulate(t1=1.0, dt=0.01), file.simulate(t1=1.0, dt=0.01)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.qdd, b.qdd) and np.array_equal(a.outputs, b.outputs)
    assert built.check().text.split("\n")[1:] == file.check().text.split("\n")[1:]  # all but the name line


def test_a_python_callable_as_a_time_function():
    calls = []

    def crank(t):  # the file's law 0.3 rad + 1 rad/s t, in Python
        calls.append(t)
        return 0.3 + t, 1.0, 0.0

    b = slider_crank(crank)
    assert '"type": "input"' in b.to_json()  # the callable is an input slot of the model
    m = b.build()
    file = mbkin.load(model("slider_crank.json"))
    a, b = m.simulate(t1=1.0, dt=0.01), file.simulate(t1=1.0, dt=0.01)
    assert a.ok and len(a) == 101
    assert np.max(np.abs(a.q - b.q)) < 1e-12 and np.max(np.abs(a.qd - b.qd)) < 1e-12
    assert np.max(np.abs(a.qdd - b.qdd)) < 1e-12
    assert len(calls) >= 101 and calls[0] == 0.0
    p = m.solve(t=0.5)
    assert abs(float(p.output("crank angle")) - 0.8) < 1e-12
    assert m.check().ok


def test_a_callables_errors_reach_python():
    def broken(t):
        if t > 0.05:
            raise RuntimeError("broken law")
        return 0.3 + t, 1.0, 0.0

    with pytest.raises(RuntimeError, match="broken law"):
        slider_crank(broken).build().simulate(t1=1.0, dt=0.01)
    with pytest.raises(TypeError, match=r"must return \(value, rate, second rate\)"):
        slider_crank(lambda t: 0.3 + t).build().solve()
    with pytest.raises(ValueError, match="cannot call the model's Python time functions"):
        slider_crank(lambda t: (0.3, 0.0, 0.0)).build().sweep({"t": [0.0]})


def test_a_builder_mistake_is_a_model_file_error_naming_the_call():
    b = slider_crank({"type": "linear", "f0": 0.3, "rate": 1.0})
    b.joint("Revolute", "extra pin", i="rod", j="slider", si=[0, 0, 0], sj=[0, 0, 0], hi="z", hj=[0, 0, 1])
    with pytest.raises(mbkin.ModelFileError) as e:
        b.build()
    assert e.value.pointer == "/joints/4/hi" and "must be 3 finite numbers" in str(e.value)
    with pytest.raises(mbkin.ModelFileError, match='/joints/0/j: no body named "crnk"'):
        c = mbkin.ModelBuilder("x")
        c.body("crank")
        c.joint("Spherical", "p", i="ground", j="crnk", si=[0, 0, 0], sj=[0, 0, 0])
        c.build(require_determined=False)
