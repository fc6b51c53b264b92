"""records.RemeshRecord / ChartSwitch: the dict form written into checkpoints reads back to the
same record, a dict without the optional keys (an older checkpoint) still loads, and the
Solution.info summaries (records.remesh_info / chart_info) read the records' fields."""
import json

import numpy as np
import pytest

from exuhoist.results.records import ChartSwitch, RemeshRecord, force_jump, relative_jump
from exuhoist.results.records import chart_info, remesh_info


def _json_default(x):
    return x.tolist() if isinstance(x, np.ndarray) else x.item()


def _remesh():
    r = RemeshRecord(t=0.4, k=-2, s_loop=731.25, energy_before=2.0e6, energy_after=2.0e6 + 3.0,
                     attachment_force_before=np.array([-4.0e5, -5.0e5]))
    r.restarted(np.array([-4.4e5, -5.1e5]), wall=0.25)
    return r


def test_jumps_are_the_relative_changes():
    r = _remesh()
    assert r.energy_jump == pytest.approx(3.0 / 2.0e6, rel=1e-12)
    # largest force change 4e4 N over the largest force before 5e5 N
    assert r.force_jump == pytest.approx(4.0e4 / 5.0e5, rel=1e-12)
    assert relative_jump(-2.0, -1.0) == 0.5
    assert force_jump([0.0, 0.0], [1.0, 1.0]) > 1e299          # no division by zero


def test_a_restart_that_measures_nothing_leaves_a_nan_jump():
    c = ChartSwitch(t=1.0, psi_from=0.0, psi_to=np.pi / 2, distance_before=0.55,
                    distance_after=0.99, energy_before=1.0, energy_after=1.0,
                    attachment_force_before=np.array([1.0, 2.0]))
    c.restarted(np.array([1.0, 2.0]), measured=False)
    assert np.isnan(c.force_jump) and c.wall is None


@pytest.mark.parametrize("make", [_remesh, lambda: ChartSwitch(
    t=2.5, psi_from=0.0, psi_to=-np.pi / 2, distance_before=0.6, distance_after=1.0,
    energy_before=5.0, energy_after=4.0, attachment_force_before=np.array([3.0, 4.0]),
    rope=1)])
def test_dict_form_survives_the_checkpoint_json(make):
    r = make()
    d = json.loads(json.dumps(r.to_dict(), default=_json_default))
    back = type(r).from_dict(d)
    assert back.to_dict().keys() == r.to_dict().keys()
    for key, v in r.to_dict().items():
        np.testing.assert_array_equal(np.asarray(back[key]), np.asarray(v), err_msg=key)
    assert isinstance(back.attachment_force_before, np.ndarray)


def test_dict_without_optional_keys_loads():
    """The keys an older checkpoint has (no rope, no wall; energy_jump stored)."""
    old = dict(t=0.2, k=1, s_loop=700.0, energy_before=1.0, energy_after=1.5, energy_jump=0.5,
               attachment_force_before=[1.0, 2.0], attachment_force_after=[1.0, 2.5],
               force_jump=0.25)
    r = RemeshRecord.from_dict(old)
    assert r.rope is None and r.wall is None and r.energy_jump == 0.5 and r["k"] == 1
    info = remesh_info(True, [old])
    assert info["remesh_wall_time"] == 0.0 and info["remesh_force_after"] == [[1.0, 2.5]]


def test_info_summaries_read_the_records():
    r = _remesh()
    info = remesh_info(True, [r])
    assert info["remesh_count"] == 1 and info["remesh_k"] == [-2]
    assert info["remesh_times"] == [0.4] and info["remesh_s_loop"] == [731.25]
    assert info["remesh_energy_jump"] == [r.energy_jump]
    assert info["remesh_max_force_jump"] == r.force_jump
    assert info["remesh_force_before"] == [[-4.0e5, -5.0e5]]
    assert info["remesh_wall_time"] == 0.25
    assert remesh_info(False, [r]) == dict(loop_following=False, remesh_count=1)
    c = ChartSwitch(t=1.0, psi_from=0.0, psi_to=np.pi / 2, distance_before=0.55,
                    distance_after=0.99, energy_before=2.0, energy_after=1.0)
    ci = chart_info([c])
    assert ci["chart_switch_psi_deg"] == [90.0] and ci["chart_switch_energy_jump"] == [-0.5]
    assert ci["chart_switch_count"] == 1 and np.isnan(ci["chart_switch_force_jump"][0])


def test_unknown_key_is_a_key_error():
    with pytest.raises(KeyError):
        _remesh()["psi_to"]
