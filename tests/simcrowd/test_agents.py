import numpy as np
import pytest

from simcrowd.crowd.agents import QUEUE, STAND, WALK, People


def _cols(store, k, group=-1, mode=WALK):
    return {
        "pid": store.new_ids(k),
        "v0": np.full(k, 1.2),
        "radius": np.full(k, 0.2),
        "height": np.full(k, 1.7),
        "mass": np.full(k, 70.0),
        "unit": np.arange(k),
        "group": np.broadcast_to(group, k),
        "mode": np.broadcast_to(mode, k),
        "reach": np.full(k, 0.5),
        "heading": np.zeros(k),
        "sink": np.full(k, -1),
        "position": np.arange(2 * k, dtype=float).reshape(k, 2),
        "target": np.zeros((k, 2)),
    }


def test_append_delete_keep_rows_and_lookups_by_id():
    people = People()
    assert people.n == 0 and people.position.shape == (0, 2) and people.mode.dtype == np.int8
    people.append(_cols(people, 3))
    people.append(_cols(people, 2, group=7))
    assert people.n == 5 and people.issued == 5 and people.pid.tolist() == [0, 1, 2, 3, 4]
    assert people.velocity.shape == (5, 2) and not people.velocity.any()  # zeros when not given
    assert people.group.dtype == np.int64 and people.group.tolist() == [-1, -1, -1, 7, 7]
    people.delete(np.array([0, 3]))
    assert people.pid.tolist() == [1, 2, 4] and people.n == 3
    assert people.row(4) == 2 and people.row(1) == 0 and 3 not in people and 2 in people
    assert people.position[people.row(4)].tolist() == [2.0, 3.0]  # its own row moved up with it
    with pytest.raises(KeyError):
        people.row(0)
    people.append(_cols(people, 1))
    assert people.pid.tolist() == [1, 2, 4, 5]  # ids are never reused
    with pytest.raises(KeyError, match="column 'sink' missing"):
        people.append({k: v for k, v in _cols(people, 1).items() if k != "sink"})


def test_walking_groups_dense_and_only_for_walkers():
    people = People()
    people.append(_cols(people, 2, group=9))
    people.append(_cols(people, 2, group=4))
    people.append(_cols(people, 2, group=6, mode=STAND))
    people.append(_cols(people, 1))
    assert people.walking_groups().tolist() == [1, 1, 0, 0, -1, -1, -1]
    people.mode[0:2] = QUEUE
    assert people.walking_groups().tolist() == [1, 1, 0, 0, -1, -1, -1]  # kept until told
    people.walking_groups_changed()
    assert people.walking_groups().tolist() == [-1, -1, 0, 0, -1, -1, -1]
    people.mode[0:2] = WALK
    people.delete(np.array([6]))  # rows changed: recomputed
    assert people.walking_groups().tolist() == [1, 1, 0, 0, -1, -1]
