"""Every openBF deck in ../shared/reference imports and runs to a written result with plain
``hemo-sim run`` (no --cycles): the deck's own cycles and convergence_tolerance decide.

Measured here (2-vCPU Xeon KVM, loaded): each deck became periodic within 1 mmHg in 4-7 beats,
well before its cap (10 or 100 beats); the six runs took 1.6-9 s each.
"""
import csv
from pathlib import Path

import pytest

from hemo_ros.cli import main

REF = Path(__file__).resolve().parents[2].parent / 'shared' / 'reference'
DECKS = sorted(REF.glob('*/openBF_*.yaml'))


@pytest.mark.slow
@pytest.mark.skipif(not DECKS, reason=f'no openBF decks under {REF}')
@pytest.mark.parametrize('deck', DECKS, ids=[p.stem for p in DECKS])
def test_openbf_deck_imports_and_runs_to_a_written_result(deck, tmp_path, capsys):
    case = tmp_path / f'{deck.stem}.yaml'
    assert main(['import-openbf', str(deck), '-o', str(case)]) == 0
    out = tmp_path / f'{deck.stem}.csv'
    code = main(['run', str(case), '--out', str(out)])
    err = capsys.readouterr().err
    assert code == 0, err
    assert 'periodic after' in err and '(pressure change below 1 mmHg)' in err
    with open(out, newline='') as f:
        rows = list(csv.reader(f))
    # plain CSV: one header line (t, then NAME/p, NAME/q, NAME/A per probe), then numbers
    assert rows[0][0] == 't' and all(c.endswith(('/p', '/q', '/A')) for c in rows[0][1:])
    values = [[float(v) for v in r] for r in rows[1:]]
    assert len(values) > 100 and all(len(r) == len(rows[0]) for r in values)
    p = [v for r in values for c, v in zip(rows[0], r) if c.endswith('/p')]
    assert 0.0 < min(p) < max(p) < 40e3           # Pa: physiological, not a blow-up
