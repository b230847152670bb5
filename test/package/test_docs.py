"""The generated docs agree with the code: docs/case-file.md is what hemo_ros.docs writes now."""
from pathlib import Path

from hemo_ros import docs

ROOT = Path(__file__).resolve().parents[2]


def test_every_schema_key_is_documented():
    documented = {(section, key) for section, key, *_ in docs.ROWS}
    expected = {(section, key) for section, keys in docs.KEYS_OF.items() for key in keys}
    assert documented == expected


def test_every_bad_value_is_refused():
    accepted = [(section, key) for section, key, _, _, where, bad in docs.ROWS
                if docs.error_for(where, key, bad) is None]
    assert accepted == []


def test_case_file_reference_is_up_to_date():
    page = (ROOT / 'docs' / 'case-file.md').read_text()
    assert page == docs.case_file_markdown(), (
        'docs/case-file.md is stale: run .venv/bin/python -m hemo_ros.docs docs/case-file.md')
