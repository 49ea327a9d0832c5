"""The compiled servo steps (``stepping.py``) against the Python loop they
replace: the same picks, bit for bit, and the same drive law."""

import math

import mujoco
import numpy as np
import pytest

from mogbench.backends.base import Uncertainty
from mogbench.backends.mujoco import pick as P
from mogbench.backends.mujoco.backend import MujocoBackend
from mogbench.backends.mujoco.bench import scripted_grasp
from mogbench.backends.mujoco.gripper_control import APPROACH_M, KI, KV, drive_force
from mogbench.grasp import Grasp
from mogbench.paths import benchmark_scene_path
from mogbench.scene.format import Scene, SceneObject, load_scene


def python_drive(target, speed, f_max, integral, closure, rate, dt):
    """The speed loop as the Python controller computed it before the kernel."""
    e = (target - closure) / APPROACH_M
    err = speed * (1.0 if e > 1.0 else -1.0 if e < -1.0 else e) - rate
    integral = max(-f_max, min(f_max, integral + KI * err * dt))
    return max(-f_max, min(f_max, KV * err + integral)), integral


def python_servo_block(backend):
    """``servo_block``'s contract, stepped by the bindings and numpy as the
    pick cycle's Python loop did: the oracle."""

    def block(_fn, _m, _d, ctrl, k0, k1, d_ctrl, qpos, qvel, fingers, g_act, request, state, dt, lin, track, t_due):
        model, data = backend.model, backend.data
        q0, q1, v0, v1 = (int(i) for i in fingers)
        integral, peak = float(state[0]), float(state[1])
        k = k0 - 1
        for k in range(k0, k1):
            force, integral = python_drive(*request, integral, float(qpos[q0] + qpos[q1]), float(qvel[v0] + qvel[v1]), dt)
            ctrl[k, g_act] = force
            data.ctrl[:] = ctrl[k]
            mujoco.mj_step(model, data)
            if track and len(lin):
                v = data.qvel[lin]
                peak = max(peak, float(np.sqrt((v * v).sum(axis=1).max())))
            if data.time >= t_due:
                break
        state[:] = integral, peak, data.time
        return k

    return block


def square(oid, cx, cy, side=0.02, mass=0.012):
    h = side / 2
    return SceneObject(oid, np.array([[cx - h, cy - h], [cx + h, cy - h], [cx + h, cy + h], [cx - h, cy + h]]), 0.02, mass)


ROW = Scene((square(0, 0.0795, 0.05), square(1, 0.1, 0.05), square(2, 0.1205, 0.05), square(3, -0.2, -0.1)))


def picks(monkeypatch, reference: bool, scene: Scene, grasps) -> list:
    """Run ``grasps`` (functions of the observed state) with the compiled
    steps or with the oracle; everything a pick leaves behind."""
    b = MujocoBackend(record=True)
    if reference:
        monkeypatch.setattr(P, "servo_block", python_servo_block(b))
    b.reset(scene, np.random.default_rng(7))
    out = []
    for choose in grasps:
        g = choose(b.observe().state)
        o = b.execute(g)
        out.append((o.to_json(), b.data.qpos.tobytes(), b.data.qvel.tobytes(), b.data.time,
                    b.cell.gripper.integral, [s[0] for s in b.last_trajectory()]))
    monkeypatch.undo()
    return out


def test_a_row_squeezed_and_carried_is_the_python_loops_bit_for_bit(monkeypatch):
    grasps = [lambda s: Grasp(0.1, 0.05, 0.0)]
    compiled = picks(monkeypatch, False, ROW, grasps)
    reference = picks(monkeypatch, True, ROW, grasps)
    assert compiled == reference
    outcome = compiled[0][0]
    assert len(outcome["in_box"]) >= 2  # the row was held: contacts, the stalled drive, the peak speed
    assert outcome["extra"]["peak_object_speed_closing_m_s"] > 0


def test_scripted_picks_on_a_benchmark_scene_are_the_python_loops_bit_for_bit(monkeypatch):
    scene = load_scene(benchmark_scene_path(1))
    grasps = [scripted_grasp] * 2
    assert picks(monkeypatch, False, scene, grasps) == picks(monkeypatch, True, scene, grasps)


def test_the_drive_law_is_the_python_controllers_bit_for_bit():
    rng = np.random.default_rng(0)
    for _ in range(20000):
        f_max = float(rng.uniform(20, 235))
        args = (float(rng.uniform(0, 0.085)), float(rng.uniform(0.02, 0.15)), f_max,
                float(rng.uniform(-1.2, 1.2) * f_max), float(rng.uniform(0, 0.085)), float(rng.normal(0, 0.1)),
                float(rng.choice([0.001, 0.002])))
        assert drive_force(*args) == python_drive(*args)
    # at the clips: the force and the integral never exceed the request
    f, i = drive_force(0.085, 0.15, 60.0, 59.9, 0.02, -0.5, 0.002)
    assert (f, i) == (60.0, 60.0) and drive_force(0.0, 0.15, 60.0, -60.0, 0.08, 0.5, 0.002) == (-60.0, -60.0)


def test_the_compiled_steps_keep_mujocos_clock(monkeypatch):
    """The kernel mirrors data.time to stop at a watcher's sample; a clock
    that drifted from MuJoCo's would sample at the wrong steps: refused."""
    b = MujocoBackend(uncertainty=Uncertainty.none())
    b.reset(ROW, np.random.default_rng(0))
    real = P.servo_block

    def drifting(*args):
        k = real(*args)
        args[12][2] += 1e-9
        return k

    monkeypatch.setattr(P, "servo_block", drifting)
    with pytest.raises(RuntimeError, match="clock"):
        b.cell.run("idle", P.hold(b.cell.ref_q(), 0.05, b.model.opt.timestep))
    assert math.isfinite(b.data.time)


def test_the_peak_speed_is_numpys_over_the_objects_bit_for_bit():
    """Objects thrown at random: after each step the kernel's peak is
    numpy's sqrt(max(|v|^2)) of the data's velocities, to the last bit."""
    from mogbench.backends.mujoco.stepping import mj_step_address, servo_block

    b = MujocoBackend(uncertainty=Uncertainty.none())
    b.reset(load_scene(benchmark_scene_path(0)), np.random.default_rng(0))
    m, d, cell = b.model, b.data, b.cell
    lin = cell._obj_lin_dof
    rng = np.random.default_rng(1)
    fingers = np.zeros(4, np.int64)
    for _ in range(300):
        d.qvel[lin] = rng.normal(0, rng.uniform(0.01, 3.0), lin.shape)
        ctrl = np.array([d.ctrl])
        state = np.array([0.0, 0.0, d.time])
        servo_block(mj_step_address(), m._address, d._address, ctrl, 0, 1, d.ctrl, d.qpos, d.qvel, fingers, -1,
                    np.array([0.0, 0.1, 60.0]), state, m.opt.timestep, lin, True, math.inf)
        v = d.qvel[lin]
        assert state[1] == float(np.sqrt((v * v).sum(axis=1).max()))
        assert state[2] == d.time
