"""The pick cycle's watchers: told of every phase in order, sampled on their own
clocks, and unable to change the run they watch."""

import numpy as np
import pytest

from mogbench.backends.base import Uncertainty
from mogbench.backends.mujoco.backend import MujocoBackend
from mogbench.backends.mujoco.watcher import Periodic, PickWatcher
from mogbench.grasp import Grasp
from mogbench.scene.format import Scene, SceneObject

CY = 0.05


def square(oid, cx, side=0.03):
    h = side / 2
    return SceneObject(oid, np.array([[cx - h, CY - h], [cx + h, CY - h], [cx + h, CY + h], [cx - h, CY + h]]),
                       0.02, 0.012)


SCENE = Scene((square(0, 0.035), square(1, 0.065), square(2, 0.16)))


class Log(PickWatcher):
    """Every hook call, and the simulated time of every sample."""

    def __init__(self, periods: dict[str, float | None], default: float | None = None) -> None:
        self.periods, self.default = periods, default
        self.calls: list[tuple[str, str, bool | None]] = []
        self.samples: list[tuple[str, float]] = []
        self.steps: dict[str, int] = {}

    def period_s(self, phase):
        return self.periods.get(phase, self.default)

    def begin(self, phase, data):
        self.calls.append(("begin", phase, None))
        self._t = data.time

    def sample(self, phase, data):
        self.samples.append((phase, float(data.time)))

    def end(self, phase, data, completed):
        self.calls.append(("end", phase, completed))


def backend(scene=SCENE):
    b = MujocoBackend(uncertainty=Uncertainty(0.0, 0.002, 0.03))
    b.reset(scene, np.random.default_rng(7))
    return b


def test_watchers_change_nothing_bit_for_bit():
    """The same two picks, watched every step by two watchers and not at all."""
    finals = []
    for watched in (False, True):
        b = backend()
        if watched:
            b.cell.watch(Log({}, default=0.0))
            b.cell.watch(Periodic(lambda d: d.contact[0].frame if d.ncon else None, 0.013))
        outs = [b.execute(Grasp(0.05, CY, 0.0)), b.execute(Grasp(0.16, CY, 0.4))]
        finals.append((b.data.qpos.tobytes(), b.data.qvel.tobytes(), [o.to_json() for o in outs]))
    assert finals[0] == finals[1]
    assert finals[0][2][0]["in_box"] == [0, 1]


def test_every_phase_is_begun_and_ended_in_the_cycle_s_order():
    b = backend()
    log = Log({})
    b.cell.watch(log)
    b.execute(Grasp(0.05, CY, 0.0))
    begun = [p for what, p, _ in log.calls if what == "begin"]
    assert begun == ["transit to the grasp", "descent", "closing", "closing", "lift", "transit to the box",
                     "release", "release"]
    # strictly paired: every begin is followed by its own end, completed
    assert log.calls[1::2] == [("end", p, True) for p in begun]
    assert log.calls[0::2] == [("begin", p, None) for p in begun]
    assert log.samples == []  # no period asked for, no samples


def test_an_aborted_phase_ends_not_completed():
    b = backend(Scene((square(0, 0.1),)))
    log = Log({})
    b.cell.watch(log)
    out = b.execute(Grasp(0.1 - 0.0455, CY, 0.0))  # the right pad lands on the square's top
    assert out.failure == "jaw came down on object 0 during the descent"
    assert ("end", "descent", False) in log.calls
    assert ("end", "transit to the grasp", True) in log.calls
    assert not any(p == "closing" for _, p, _ in log.calls)


def test_sampling_clocks_per_phase_and_across_phase_boundaries():
    b = backend()
    every_step = Log({"closing": 0.0})
    periodic = Log({"transit to the grasp": None}, default=0.05)
    b.cell.watch(every_step)
    b.cell.watch(periodic)
    b.execute(Grasp(0.05, CY, 0.0))
    costs = b.cell.phase_costs
    # every step of the closing phases, and nothing in any other phase
    assert {p for p, _ in every_step.samples} == {"closing"}
    assert len(every_step.samples) == costs["closing"].steps
    # never in the phase that asked for none; from the descent on, 0.05 s apart to within a step (2 ms in the
    # descent, 1 ms after), across the phases' boundaries as within them
    phases = [p for p, _ in periodic.samples]
    assert phases[0] == "descent" and "transit to the grasp" not in phases
    gaps = np.diff([s for _, s in periodic.samples])
    assert sum(phases[i] != phases[i + 1] for i in range(len(gaps))) == 4  # descent, closing, lift, carry, release
    assert gaps.min() >= 0.05 - 1e-9 and gaps.max() <= 0.05 + 0.002 + 1e-9
    sampled_s = sum(c.robot_s for p, c in costs.items() if p != "transit to the grasp")
    assert len(phases) == pytest.approx(sampled_s / 0.05, rel=0.05)


def test_unwatch_stops_the_calls_and_a_negative_period_is_refused():
    b = backend()
    log = Log({}, default=0.1)
    with b.cell.watching(log):
        b.execute(Grasp(0.05, CY, 0.0))
    n = (len(log.calls), len(log.samples))
    assert n[0] > 0 and n[1] > 0
    b.execute(Grasp(0.16, CY, 0.0))
    assert (len(log.calls), len(log.samples)) == n
    with pytest.raises(ValueError, match="period"):
        Periodic(lambda d: None, -0.1)
