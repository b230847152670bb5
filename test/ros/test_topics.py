"""The topic table (hemo_ros/ros/topics.py): rows, their expansion, the network listing and
the table of docs/node.md, without a node."""
from pathlib import Path

from hemo_ros.ros.topics import BY_NAME, ROWS, describe, expand, markdown_table, topic_token

ROOT = Path(__file__).resolve().parents[2]


def test_docs_hold_the_generated_topic_table():
    assert markdown_table() in (ROOT / 'docs' / 'node.md').read_text()


def test_every_name_is_written_once_and_every_row_is_complete():
    assert len(BY_NAME) == len(ROWS)
    for row in ROWS:
        assert row.type_name.count('/msg/') == 1 and row.qos in ('sensor', 'reliable', 'latched')
        assert row.rate and row.units and row.description, row.name
        assert ('{name}' in row.name) == (row.each not in ('', 'pulse_wave_velocity', 'heart',
                                                           'monitor', 'simulated_clock')), row.name


def test_rows_are_made_per_item_with_tokens_and_listed_by_case_name():
    items = {'segment': ['a-1', 'b'], 'probe': ['mid'], 'heart': []}
    topics = expand(items)
    names = [t.name for t in topics]
    assert names[:4] == ['segments/a_1/pressure', 'segments/b/pressure', 'segments/a_1/flow',
                         'segments/b/flow']
    assert 'probes/mid/systolic' in names and 'vitals/heart_rate' in names
    assert 'vitals/ejection_fraction' not in names and '/clock' not in names
    assert {'network', '/diagnostics', 'inlet/waveform', 'scenario/action'} <= set(names)
    listed = describe(topics)
    assert listed['segments']['a-1'] == {'pressure': 'segments/a_1/pressure',
                                         'flow': 'segments/a_1/flow'}
    assert listed['probes'] == {'mid': 'probes/mid/pressure'}
    assert listed['vitals']['probes']['mid']['mean'] == 'probes/mid/mean'
    assert listed['inputs'] == {'waveform': 'inlet/waveform', 'flow': 'inlet/flow',
                                'scenario_action': 'scenario/action'}


def test_topic_tokens():
    assert topic_token('aorta mid') == 'aorta_mid' and topic_token('2nd') == 'n_2nd'
