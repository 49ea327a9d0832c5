"""A prism's vertex pressed on a fixed face, then turned about the edge: which edge contact carries the moment?

Run from a checkout with ``strip_contact.patch`` applied (README.md here): prints, for the rolling edge contact
(the cell's) and the two-point strip, the turn of a triangle whose apex is pressed on a fixed square's face with
F = 10 N while a torque of tau x a F about the edge (a = 0.5 mm, the taped set's object-object patch) and a
force of t x mu F along the face act on it; zero gravity, no table contact, 1 ms steps, 0.6 s.
"""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np

from mogbench.backends.mujoco import materials
from mogbench.backends.mujoco.world import build_spec
from mogbench.scene.format import Scene, SceneObject

F, A, MU, L, W = 10.0, 0.0005, 0.5, 0.03, 0.02


def world(edge_contact: str):
    square = SceneObject(0, np.array([[0.02, 0.02], [0.05, 0.02], [0.05, 0.05], [0.02, 0.05]]), 0.02, 0.02)
    x0 = 0.05  # the triangle's apex on the square's face x = 0.05, its centroid on the line y = 0.035
    tri = SceneObject(1, np.array([[x0, 0.035], [x0 + L, 0.035 - W / 2], [x0 + L, 0.035 + W / 2]]), 0.02, 0.01)
    cell = replace(materials.DEFAULT_CELL_MATERIALS, edge_contact=edge_contact)
    spec = build_spec(Scene((square, tri)), "frictional", with_arm=False, cell=cell)
    spec.delete(spec.joint("obj_0_free"))  # the square is fixed
    for b in ("obj_0", "obj_1"):
        spec.body(b).pos = [spec.body(b).pos[0], spec.body(b).pos[1], 0.03]  # off the table
        spec.body(b).sleep = mujoco.mjtSleepPolicy.mjSLEEP_AUTO
    spec.option.gravity = [0, 0, 0]
    spec.option.timestep = 0.001
    m = spec.compile()
    return m, mujoco.MjData(m)


def turn_deg(edge_contact: str, tau: float, t: float) -> list[float]:
    m, d = world(edge_contact)
    b = m.body("obj_1").id
    ft = t * MU * F
    # the tangential force acts at the apex: at the centroid, plus its moment about it ((-2L/3) x ft)
    torque = tau * A * F - (2 * L / 3) * ft
    out = []
    for k in range(600):
        d.xfrc_applied[b] = [-F, ft, 0.0, 0.0, 0.0, torque]
        mujoco.mj_step(m, d)
        if k in (199, 399, 599):
            q = d.xquat[b]
            out.append(round(float(np.degrees(2 * np.arctan2(q[3], q[0]))), 2))
    return out


if __name__ == "__main__":
    print("edge contact  tau/(aF)  t/(muF)  turn at 0.2 / 0.4 / 0.6 s [deg]")
    for ec in materials.EDGE_CONTACTS:
        for tau, t in ((0.0, 0.0), (0.25, 0.0), (0.5, 0.0), (2.0, 0.0), (0.0, 0.8)):
            print(f"{ec:12s}  {tau:8.2f}  {t:7.2f}  {turn_deg(ec, tau, t)}")
    # (With a tangential force, both turn onto the triangle's side: a force pushing the prism at its centroid
    # towards its apex is a strut on a pin, unstable once the turn exceeds a / (2L/3) = 1.4 deg.)
