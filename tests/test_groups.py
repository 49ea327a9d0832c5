from mogbench.gripper import ROBOTIQ_2F85 as G
from mogbench.planning.groups import create_obj_groups, rank_obj_groups
from tests.conftest import make_state, square


def test_groups_use_half_the_opening_as_radius_and_include_singletons():
    # 0 and 1 are 40 mm apart (< 42.5 mm); 2 is 45 mm from 1 and 85 mm from 0.
    st = make_state(square(0, 0, 0.02), square(0.04, 0, 0.02), square(0.085, 0, 0.02))
    groups = set(create_obj_groups(st, G))
    assert groups == {(0, 1), (0,), (1,), (2,)}


def test_duplicates_removed_and_ranked_largest_first():
    st = make_state(square(0, 0, 0.01), square(0.02, 0, 0.01), square(0.0, 0.02, 0.01))
    groups = create_obj_groups(st, G)
    assert len(groups) == len(set(groups))
    ranked = rank_obj_groups(groups)
    assert ranked[0] == (0, 1, 2)
    assert [len(g) for g in ranked] == sorted((len(g) for g in ranked), reverse=True)


def test_group_size_is_capped_at_n_g_max_keeping_the_nearest():
    st = make_state(*(square(0.008 * k, 0, 0.006) for k in range(6)))
    groups = create_obj_groups(st, G, max_group_size=4)
    assert max(len(g) for g in groups) == 4
    assert (0, 1, 2, 3) in groups


def test_equal_sizes_are_shuffled_by_the_generator_and_reproducibly():
    import numpy as np

    st = make_state(*(square(0.1 * k, 0, 0.01) for k in range(8)))
    groups = create_obj_groups(st, G)
    a = rank_obj_groups(groups, np.random.default_rng(1))
    b = rank_obj_groups(groups, np.random.default_rng(1))
    c = rank_obj_groups(groups, np.random.default_rng(2))
    assert a == b and a != c and sorted(a) == sorted(groups)
