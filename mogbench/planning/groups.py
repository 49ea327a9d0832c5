"""CreateObjGroups and RankObjGroups of Alg. 1."""

from __future__ import annotations

import numpy as np

from mogbench.gripper import GripperSpec
from mogbench.state import State


def create_obj_groups(state: State, gripper: GripperSpec, max_group_size: int = 4) -> list[tuple[int, ...]]:
    """For each object, the group of objects whose centres lie within half the
    gripper's maximum opening of its centre, plus every single-object group;
    duplicates removed. A group keeps the seed object and its nearest
    neighbours up to ``max_group_size`` (N_g^max: more cannot fit between the
    jaws). Groups are tuples of ids sorted ascending."""
    if len(state) == 0:
        return []
    ids = np.array(state.ids)
    c = state.centroids()
    dist = np.linalg.norm(c[:, None, :] - c[None, :, :], axis=2)
    groups: dict[tuple[int, ...], None] = {}
    for k in range(len(ids)):
        near = np.flatnonzero(dist[k] <= gripper.group_radius)
        near = near[np.argsort(dist[k, near], kind="stable")][:max_group_size]
        groups[tuple(sorted(int(i) for i in ids[near]))] = None
    for i in ids:
        groups[(int(i),)] = None
    return list(groups)


def rank_obj_groups(
    groups: list[tuple[int, ...]], random_state: np.random.Generator | None = None
) -> list[tuple[int, ...]]:
    """Largest first (Alg. 1, RankObjGroups). The paper ranks by size only;
    groups of equal size come in random order from ``random_state``, so that
    after a failed pick the next plan does not return to the very same group
    by a fixed tie-break (a lexicographic one made Frictional SOG retry one
    toppled object until its episode ended). Without a generator the ties are
    lexicographic."""
    if random_state is None:
        return sorted(groups, key=lambda g: (-len(g), g))
    order = random_state.permutation(len(groups))
    return sorted((groups[k] for k in order), key=len, reverse=True)
