"""hemo_node's parameter table (hemo_ros/ros/parameters.py), without starting a node."""
from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from hemo_ros.case import load_case
from hemo_ros.ros.parameters import PARAMETERS, SPECS, check_value

ROOT = Path(__file__).resolve().parents[2]


def test_every_default_passes_its_own_check_and_the_shipped_params_file_too():
    for spec in PARAMETERS:
        assert check_value(spec.name, spec.default) == '', spec.name
    shipped = yaml.safe_load((ROOT / 'config' / 'hemo_node.yaml').read_text())
    values = shipped['hemo_node']['ros__parameters']
    assert set(values) <= set(SPECS)
    for name, value in values.items():
        assert check_value(name, value) == '', name


@pytest.mark.parametrize('name,value', [
    ('flow_scale', 0.0),            # inside the old documented range: the solver thread died
    ('flow_scale', -1.0), ('heart_rate_scale', 0.0), ('resistance_scale', float('nan')),
    ('dt', 5e-7), ('publish_rate_hz', 0.0), ('max_inlet_flow', 0.0), ('qos_depth', 0),
    ('max_sim_time', float('inf')), ('flow_scale', True), ('flow_scale', 'x')])
def test_refused_values_get_the_reason_naming_the_parameter_and_the_range(name, value):
    reason = check_value(name, value)
    assert reason.startswith(f'{name} must be') and f'got {value!r}' in reason


def test_the_live_scales_accept_only_what_the_solver_accepts():
    for name in ('heart_rate_scale', 'flow_scale', 'resistance_scale'):
        spec = SPECS[name]
        assert spec.live and spec.lo > 0.0 and spec.solver_rule is not None
        assert check_value(name, spec.lo) == '' and check_value(name, spec.hi) == ''


def test_descriptors_carry_description_range_and_read_only():
    d = SPECS['flow_scale'].descriptor()
    assert not d.read_only and d.description
    assert (d.floating_point_range[0].from_value, d.floating_point_range[0].to_value) == (0.1, 5.0)
    d = SPECS['qos_depth'].descriptor()
    assert d.read_only
    assert (d.integer_range[0].from_value, d.integer_range[0].to_value) == (1, 1000)
    assert SPECS['case'].descriptor().read_only
    assert SPECS['flow_scale'].descriptor() is not SPECS['flow_scale'].descriptor()


def test_docs_table_lists_every_parameter_with_its_refusal_message():
    text = (ROOT / 'docs' / 'node.md').read_text()
    table = text[text.index('## Parameters'):text.index('## Topics')]
    rows = [line.split('`')[1] for line in table.splitlines() if line.startswith('| `')]
    assert sorted(rows) == sorted(spec.name for spec in PARAMETERS)     # each once, no other
    for spec in PARAMETERS:
        assert f'| `{spec.name}` |' in table, spec.name
        if spec.reason:
            assert spec.reason in table, spec.name


def test_flow_scale_on_a_case_with_a_heart_is_refused_with_what_to_use_instead():
    heart = load_case(ROOT / 'config' / 'cases' / 'adult_live.yaml')
    inflow = load_case(ROOT / 'config' / 'cases' / 'default.yaml')
    reason = check_value('flow_scale', 0.6, heart)
    assert 'has a heart' in reason and 'contractility' in reason and 'got flow_scale = 0.6' \
        in reason
    assert check_value('flow_scale', 1.0, heart) == ''        # the default does nothing
    assert check_value('flow_scale', 0.6, inflow) == ''
    assert check_value('resistance_scale', 2.0, heart) == ''
