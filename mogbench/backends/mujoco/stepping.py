"""The servo loop's inner steps, compiled: MuJoCo stepped through a block of
servo references with the gripper's drive law, without returning to Python.

A pick is about 7200 MuJoCo steps. Between two of them the cell does little:
it writes the arm's next servo reference, runs the gripper's speed loop
(``gripper_control.drive_force``) and, while the jaws close, notes the fastest
object. In Python that bookkeeping cost 10-20 us per step, a fifth of a step's
CPU on the benchmark machine. Here it runs in a numba kernel that calls
MuJoCo's C ``mj_step`` itself, for every step up to the next one after which
the pick cycle has something to look at (an event check, a sanity check, a
watcher's sample, the end of the phase); ``pick.Cell.run`` runs those checks
in Python as before, after the same steps. The arithmetic is the Python
loop's, operation for operation, so a pick gives the same state bit for bit
(``tests/test_mujoco_stepping.py`` compares the two loops).

``mj_step`` is called through its address in the ``libmujoco`` that the
``mujoco`` package loaded (the same library, so the same model and data
structs), with the model and data pointers the bindings expose. One thing the
bindings do is not done here: turning MuJoCo's fatal errors (``mju_error``,
e.g. an arena too small for the contacts) into ``mujoco.FatalError``; MuJoCo's
own handler prints the error and ends the process with status 1 instead. The
cell's arena is about 350 times what a pick uses (docs/mujoco.md, "The
compiled servo steps"); the warnings it can meet are read by the pick cycle's
sanity check after the block as before.
"""

from __future__ import annotations

import ctypes
import functools
import math
from pathlib import Path

import mujoco
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from mogbench.jit import kernel

from .gripper_control import drive_force


@functools.cache
def mj_step_address() -> int:
    """The address of ``mj_step`` in the MuJoCo library the bindings use."""
    here = Path(mujoco.__file__).parent
    libs = sorted(here.glob("libmujoco.so*")) + sorted(here.glob("libmujoco*.dylib")) + sorted(here.glob("mujoco*.dll"))
    if not libs:
        raise ImportError(f"no MuJoCo shared library beside the bindings in {here}")
    lib = ctypes.CDLL(str(libs[0]))  # already loaded by the bindings: the same handle
    address = ctypes.cast(lib.mj_step, ctypes.c_void_p).value
    if not address:  # a null address would crash the kernel's first step, not raise
        raise ImportError(f"mj_step resolved to a null address in {libs[0]}")
    return int(address)


@intrinsic
def _mj_step(typingctx, fn, model, data):  # type: ignore[no-untyped-def]
    """``((void (*)(const mjModel*, mjData*)) fn)(model, data)``: the address
    is an argument, not a constant, so the kernel stays cacheable on disk."""
    sig = types.void(types.intp, types.intp, types.intp)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        fn_addr, m, d = args
        ptr = ir.IntType(8).as_pointer()
        fn_type = ir.FunctionType(ir.VoidType(), [ptr, ptr])
        builder.call(builder.inttoptr(fn_addr, fn_type.as_pointer()), [builder.inttoptr(m, ptr), builder.inttoptr(d, ptr)])
        return context.get_dummy_value()

    return sig, codegen


@kernel(
    "int64(intp, intp, intp, float64[:, ::1], int64, int64, float64[::1], float64[::1], float64[::1], "
    "int64[::1], int64, float64[::1], float64[::1], float64, int64[:, ::1], boolean, float64)"
)
def servo_block(
    step_fn: int,
    model: int,
    data: int,
    ctrl: np.ndarray,
    k0: int,
    k1: int,
    d_ctrl: np.ndarray,
    qpos: np.ndarray,
    qvel: np.ndarray,
    fingers: np.ndarray,
    g_act: int,
    request: np.ndarray,
    state: np.ndarray,
    dt: float,
    obj_lin_dof: np.ndarray,
    track: bool,
    t_due: float,
) -> int:
    """Steps ``k0`` .. ``k1 - 1`` of a phase; returns the index of the last one
    taken, which is ``k1 - 1`` unless the simulated time reached ``t_due``
    (a watcher's next sample) first.

    ``ctrl`` holds one row of actuator controls per step (the arm's servo
    references); each step the gripper's force is written into its row at
    ``g_act``, the row is copied into ``d_ctrl`` (``data.ctrl``) and MuJoCo
    steps. ``fingers`` = the two finger joints' qpos and dof addresses;
    ``request`` = the gripper request (closure, speed, force); ``state`` =
    [the drive's integral, the peak object speed, the simulated time], read
    and written back. ``qpos``, ``qvel`` and ``d_ctrl`` are views of the
    data's own arrays. With ``track``, the fastest object (linear dofs
    ``obj_lin_dof``) raises the peak speed."""
    q0, q1, v0, v1 = fingers[0], fingers[1], fingers[2], fingers[3]
    target, speed, f_max = request[0], request[1], request[2]
    integral, peak, t = state[0], state[1], state[2]
    nu = d_ctrl.shape[0]
    n_obj = obj_lin_dof.shape[0]
    k = k0 - 1
    for k in range(k0, k1):
        if g_act >= 0:
            force, integral = drive_force(target, speed, f_max, integral, qpos[q0] + qpos[q1], qvel[v0] + qvel[v1], dt)
            ctrl[k, g_act] = force
        for j in range(nu):
            d_ctrl[j] = ctrl[k, j]
        _mj_step(step_fn, model, data)
        t += dt  # MuJoCo advances data.time by the same addition (checked by the caller)
        if track and n_obj > 0:
            # as numpy's sqrt(((v * v).sum(axis=1)).max()): a NaN anywhere leaves the peak as it was
            fastest = -1.0
            nan = False
            for i in range(n_obj):
                a, b, c = qvel[obj_lin_dof[i, 0]], qvel[obj_lin_dof[i, 1]], qvel[obj_lin_dof[i, 2]]
                s = a * a + b * b + c * c
                if math.isnan(s):
                    nan = True
                elif s > fastest:
                    fastest = s
            if not nan:
                s = math.sqrt(fastest)
                if s > peak:
                    peak = s
        if t >= t_due:
            break
    state[0], state[1], state[2] = integral, peak, t
    return k
