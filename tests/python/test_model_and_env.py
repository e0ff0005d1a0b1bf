"""The nominal model's functions against independent references, and the step interface."""
import numpy as np
import pytest

import armsim


@pytest.fixture(scope="module")
def scene():
    return armsim.load_scene("rectangle")


def test_forward_kinematics_is_the_logged_end_effector(scene):
    s = armsim.run(scene, "ctc", duration=1).series
    m = armsim.NominalModel(scene)
    assert isinstance(m, armsim.NominalModel)
    for row in range(0, len(s["t"]), 17):
        q = np.array([s["q1"][row], s["q2"][row], s["q3"][row]])
        ee = np.array([s["ee_x"][row], s["ee_y"][row], s["ee_z"][row]])
        assert np.allclose(m.position(q), ee, atol=1e-12, rtol=0)


def test_jacobian_is_the_derivative_of_the_position(scene):
    m = armsim.NominalModel(scene)
    q = np.array([0.3, 0.5, -1.1])
    J = m.jacobian(q)
    h = 1e-6
    for j in range(3):
        dq = np.zeros(3)
        dq[j] = h
        assert np.allclose((m.position(q + dq) - m.position(q - dq)) / (2 * h), J[:, j], atol=1e-8)


def test_inverse_kinematics_inverts_the_position(scene):
    m = armsim.NominalModel(scene)
    q = np.array([0.2, 0.4, -1.0])
    back = m.inverse_kinematics(m.position(q), q + 0.01)
    assert back is not None and np.allclose(m.position(back), m.position(q), atol=1e-10)
    assert m.inverse_kinematics(np.array([10.0, 0.0, 0.0]), q) is None


def test_dynamics_are_consistent(scene):
    m = armsim.NominalModel(scene)
    q, qd = np.array([0.1, 0.6, -1.2]), np.array([0.2, -0.1, 0.3])
    M = m.mass_matrix(q)
    assert np.allclose(M, M.T, atol=1e-12) and np.all(np.linalg.eigvalsh(M) > 0)
    # At rest (no friction), inverse dynamics is affine in qddot with slope M and offset g.
    zero = np.zeros(3)
    g = m.inverse_dynamics(q, zero, zero)
    assert np.allclose(g, m.bias_forces(q, zero), atol=1e-10)
    for j in range(3):
        e = np.eye(3)[j]
        assert np.allclose(m.inverse_dynamics(q, zero, e) - g, M[:, j], atol=1e-10)
    with pytest.raises(ValueError, match="q: 2 values given, the arm has 3 joints"):
        m.mass_matrix(np.zeros(2))


def test_voltages_are_the_motors_inverse_model(scene):
    m = armsim.NominalModel(scene)
    tau, qd = np.array([1.0, -2.0, 0.5]), np.array([0.3, 0.1, -0.2])
    v = m.voltages(tau, qd)
    for i, p in enumerate(m.motors):
        expected = p["Ra"] / p["KT"] * (tau[i] / p["gear"] + (p["Bm"] + p["KE"] * p["KT"] / p["Ra"]) * p["gear"] * qd[i])
        assert v[i] == pytest.approx(expected, rel=1e-12)


def test_env_steps_the_plant_as_a_run_does(scene):
    # Zero volts held at 1 ms are what the built-in `constant` controller does.
    run = armsim.run(scene, "constant", duration=0.5)
    env = armsim.Env(scene, sample_time=0.001, duration=0.5)
    obs, info = env.reset(seed=3)
    assert obs.shape == (env.observation_size,) == (2 * 3 + 6,)
    assert env.action_size == 3
    rows = {}
    step = 0
    while True:
        obs, reward, terminated, truncated, info = env.step(np.zeros(3))
        step += 1
        if step % 10 == 0:  # the run logs every 10 ms
            rows[step // 10] = (obs, reward, info)
        if terminated or truncated:
            break
    assert truncated and not terminated and step == 500
    for row, (obs, reward, info) in rows.items():
        q = np.array([run.series[f"q{j}"][row] for j in (1, 2, 3)])
        assert np.array_equal(obs[:3], q)
        assert reward == pytest.approx(-run.series["dp"][row], rel=1e-12)
        assert info["time"] == pytest.approx(run.series["t"][row], abs=1e-12)
    with pytest.raises(ValueError, match="the episode has ended"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="3 finite voltages needed"):
        env.reset()
        env.step(np.zeros(2))


def test_scenes_and_controllers_are_listed():
    assert {"rectangle", "circle"} <= set(armsim.scenes())
    assert {"nmpc", "ctc", "nmpc-model"} <= set(armsim.controllers())
    scene = armsim.load_scene("circle")
    assert scene.name == "circle" and scene.joints == 3 and scene.duration > 25
    p, v, a = scene.reference(1.0)
    assert p.shape == v.shape == a.shape == (3,)
    assert np.all(np.isfinite(np.concatenate([p, v, a]))) and scene.path_speed > 0
