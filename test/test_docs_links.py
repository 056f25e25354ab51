"""Every link of the docs to a section (``file.md#anchor``, ``#anchor``) finds its heading."""

from pathlib import Path
import re

ROOT = Path(__file__).resolve().parents[1]
DOCS = sorted((ROOT / 'docs').glob('*.md')) + [ROOT / 'README.md']
LINK = re.compile(r'\]\(([\w./-]*\.md)?#([\w-]+)\)')


def _anchors(path: Path) -> set:
    """Return the anchors of the headings of ``path`` (GitHub's: lower case, - for spaces)."""
    out = set()
    for line in path.read_text(encoding='utf-8').splitlines():
        m = re.match(r'#+ (.*)', line)
        if m:
            out.add(re.sub(r'[^\w -]', '', m.group(1).strip().lower()).replace(' ', '-'))
    return out


def test_every_link_to_a_section_finds_its_heading():
    checked = 0
    for doc in DOCS:
        for target, anchor in LINK.findall(doc.read_text(encoding='utf-8')):
            path = (doc.parent / target) if target else doc
            assert path.exists(), f'{doc.name}: {target} does not exist'
            assert anchor in _anchors(path), f'{doc.name}: no heading #{anchor} in {path.name}'
            checked += 1
    assert checked
