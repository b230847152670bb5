"""Memory estimates before allocating: a case that would not fit is refused, naming the field."""
from __future__ import annotations

import copy
import dataclasses

import pytest

from hemo_ros.case import case_from_dict
from hemo_ros.docs import BASE
from hemo_ros.patient.memory import (
    BASE_BYTES,
    BYTES_PER_1D_ELEMENT,
    available_bytes,
    check_case_memory,
    model_bytes,
    samples_bytes,
)
from hemo_ros.patient.model import build_model

CASE = case_from_dict(copy.deepcopy(BASE), 'base.yaml')


def test_meminfo_is_read_in_bytes(tmp_path):
    info = tmp_path / 'meminfo'
    info.write_text('MemTotal:       24000000 kB\nMemAvailable:   20000000 kB\n')
    assert available_bytes(info) == 20000000 * 1024.0
    assert available_bytes(tmp_path / 'absent') is None


def test_estimate_grows_with_the_mesh():
    n = sum(v.elements for v in CASE.vessels)
    assert model_bytes(CASE) == pytest.approx(BASE_BYTES + BYTES_PER_1D_ELEMENT * n)
    one = model_bytes(CASE, n_r=8, n_z=100, vessel=CASE.vessels[0].name)
    assert model_bytes(CASE, n_r=16, n_z=100, vessel=CASE.vessels[0].name) - BASE_BYTES \
        == pytest.approx(2 * (one - BASE_BYTES))
    assert samples_bytes(10.0, 1e-3, 9) == pytest.approx(2 * 8 * 10001 * 10)


def test_a_case_too_large_for_the_machine_is_refused_before_building(monkeypatch):
    fine = model_bytes(CASE)
    check_case_memory(CASE, available=2 * fine)                 # fits: no error
    with pytest.raises(ValueError, match=r'base.yaml: vessels\[\*\].elements: needs about'
                                         r'.* GB.*Fix: use fewer elements'):
        check_case_memory(CASE, available=fine)
    monkeypatch.setattr('hemo_ros.patient.memory.available_bytes', lambda: 1e6)
    with pytest.raises(ValueError, match='more than the 0.0 GB'):
        build_model(CASE)


def test_real_machine_takes_a_shipped_case_and_refuses_a_billion_elements():
    vessel = dataclasses.replace(CASE.vessels[0], elements=10**9)
    huge = dataclasses.replace(CASE, vessels=(vessel, *CASE.vessels[1:]))
    if available_bytes() is None:
        pytest.skip('no /proc/meminfo')
    check_case_memory(CASE)
    with pytest.raises(ValueError, match='GB'):
        check_case_memory(huge)
