"""Controllers written in Python, beside the built-in ones."""
import re
import threading
import traceback

import numpy as np
import pytest

import armsim


class ComputedTorque(armsim.Controller):
    """ctc's law (controllers/computed_torque.cc) on the nominal model armsim exposes."""
    sample_time = 0.001
    kp, kv = 12.0, 7.0

    def reset(self, setup):
        self.setup, self.model = setup, setup.model

    def compute(self, t, q, qdot):
        q_r, qdot_r, qddot_r = self.setup.joint_reference(t)
        qddot = qddot_r + self.kv * (qdot_r - qdot) + self.kp * (q_r - q)
        wanted = qdot_r + self.kp / self.kv * (q_r - q)  # dry friction along the motion asked for
        tau = self.model.inverse_dynamics(q, qdot, qddot, friction_velocity=wanted)
        limit = self.setup.voltage_limit
        return np.clip(self.model.voltages(tau, qdot), -limit, limit)


class JointPd(armsim.Controller):
    """PD on the joint reference plus gravity and back-EMF feed-forward; reports its error."""
    name = "py-pd"
    sample_time = 0.002

    def reset(self, setup):
        self.setup, self.model = setup, setup.model
        self.error = np.zeros(setup.joints)

    def compute(self, t, q, qdot):
        q_r, qdot_r, _ = self.setup.joint_reference(t)
        self.error = q_r - q
        m = np.diag(self.model.mass_matrix(q))
        tau = self.model.bias_forces(q, qdot) + m * (400.0 * self.error + 40.0 * (qdot_r - qdot))
        return self.model.voltages(tau, qdot)

    def diagnostic_names(self):
        return [f"error{i + 1}" for i in range(len(self.error))]

    def diagnostics(self):
        return list(self.error)


def test_python_computed_torque_matches_the_builtin_ctc():
    scene = armsim.load_scene("circle")  # the 8 kg payload arrives at 25 s
    ours = armsim.run(scene, ComputedTorque(), duration=30)
    theirs = armsim.run(scene, "ctc", duration=30)
    for j in range(1, scene.joints + 1):
        assert np.max(np.abs(ours.series[f"q{j}"] - theirs.series[f"q{j}"])) <= 1e-9


def test_python_pd_reaches_the_rectangle_beside_the_builtins():
    results = armsim.compare("rectangle", [JointPd(), "ctc"], duration=8)
    assert list(results) == ["py-pd", "ctc"]
    pd = results["py-pd"]
    assert pd.complete
    assert pd.summary["transition_time_s"] is not None and pd.summary["transition_time_s"] < 4
    assert pd.summary["rmse_after_reach_mm"] < 1.0
    assert pd.summary["sample_time_s"] == 0.002
    # Its diagnostics are diag_* columns, logged at its samples.
    assert "diag_error1" in pd.series and np.all(np.isfinite(pd.series["diag_error3"][1:]))


class Failing(armsim.Controller):
    def compute(self, t, q, qdot):
        if t >= 0.25:
            raise ZeroDivisionError(f"failing on purpose at t = {t:.3f}")
        return np.zeros(len(q))


def test_an_exception_in_a_controller_ends_the_run_with_its_traceback():
    with pytest.raises(ZeroDivisionError, match="failing on purpose at t = 0.250") as info:
        armsim.run("rectangle", Failing(), duration=1)
    frames = traceback.extract_tb(info.tb)
    assert frames[-1].name == "compute" and frames[-1].filename == __file__
    # The process goes on: the next run works.
    assert armsim.run("rectangle", "ctc", duration=0.1).complete


@pytest.mark.parametrize("volts,message", [
    (lambda q: np.zeros(len(q) + 1), "returned 4 voltages at t = 0 s; the arm has 3 motors"),
    (lambda q: np.zeros(len(q) - 1), "returned 2 voltages at t = 0 s; the arm has 3 motors"),
    (lambda q: np.full(len(q), np.nan), "returned a non-finite voltage (nan) for joint 1"),
])
def test_wrong_voltages_are_refused(volts, message):
    class Wrong(armsim.Controller):
        def compute(self, t, q, qdot):
            return volts(q)

    with pytest.raises(RuntimeError, match=re.escape(message)):
        armsim.run("rectangle", Wrong(), duration=0.1)


def test_a_bad_sample_time_is_input_error():
    class Slow(armsim.Controller):
        sample_time = 0.0015  # not a multiple of the 1 ms physics step

        def compute(self, t, q, qdot):
            return np.zeros(len(q))

    with pytest.raises(armsim.InputError, match="controller 'Slow': sample_time"):
        armsim.run("rectangle", Slow(), duration=0.1)
    Slow.sample_time = -1
    with pytest.raises(armsim.InputError, match="sample_time must be"):
        armsim.run("rectangle", Slow(), duration=0.1)


def test_the_gil_is_released_while_cpp_runs():
    done = threading.Event()
    ticks = 0

    def work():
        armsim.run("circle", "ctc", duration=20)
        done.set()

    thread = threading.Thread(target=work)
    thread.start()
    while not done.is_set():
        ticks += 1
    thread.join()
    # Holding the GIL for the whole run would leave this thread a handful of turns at most.
    assert ticks > 10000
