"""docs/reliability.md keeps its counts and its tests true: the table "At a glance"."""

from pathlib import Path
import re

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / 'docs' / 'reliability.md'


def _sections():
    """Return {heading: text} of the page's ``## `` sections."""
    parts = re.split(r'^## ', DOC.read_text(encoding='utf-8'), flags=re.M)[1:]
    return {p.split('\n', 1)[0].strip(): p.split('\n', 1)[1] for p in parts}


def _first_table(text):
    """Return the body rows of the first Markdown table in ``text``."""
    rows, started = [], False
    for line in text.split('\n'):
        if line.startswith('|'):
            started = True
            rows.append(line)
        elif started:
            break
    return rows[2:]


def test_the_counts_at_a_glance_are_the_rows_of_each_section():
    sections = _sections()
    glance = _first_table(sections['At a glance'])
    assert glance
    for row in glance:
        cells = [c.strip() for c in row.strip('|').split('|')]
        anchor = re.match(r'\[[^\]]+\]\(#([^)]+)\)', cells[0]).group(1)
        heading = next(h for h in sections
                       if re.sub(r'[^a-z0-9 -]', '', h.lower()).replace(' ', '-') == anchor)
        assert len(_first_table(sections[heading])) == int(cells[1]), (heading, cells[1])


def test_every_test_a_row_names_exists():
    sources = '\n'.join(p.read_text(encoding='utf-8') for p in (ROOT / 'test').glob('*.py'))
    defined = set(re.findall(r'^def (test_\w+)', sources, flags=re.M))
    sections = _sections()
    for heading in ('2. Faults', '5. Floods and oversized messages'):
        rows = _first_table(sections[heading])
        assert rows, heading
        for row in rows:
            named = re.findall(r'`(test_\w+)', row) + re.findall(r'`test/(test_\w+)\.py`', row)
            assert named, f'a row of {heading!r} names no test: {row[:80]}'
            for name in named:
                assert name in defined or (ROOT / 'test' / f'{name}.py').exists(), name
