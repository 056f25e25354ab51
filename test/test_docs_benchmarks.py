"""The docs' benchmark tables are the committed runs' JSON, rendered (no figure by hand)."""

import importlib.util
import json
from pathlib import Path
import re
import sys

ROOT = Path(__file__).resolve().parents[1]
BLOCK = re.compile(r'<!-- generated: benchmarks/(bench_\w+)\.py --render (\S+) -->\n'
                   r'(.*?)<!-- end generated -->', re.S)


def _tables(script: str):
    """Return ``tables`` of ``benchmarks/<script>.py`` (its siblings importable, as run)."""
    here = str(ROOT / 'benchmarks')
    if here not in sys.path:
        sys.path.insert(0, here)
    spec = importlib.util.spec_from_file_location(script, ROOT / 'benchmarks' / f'{script}.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.tables


def test_every_benchmark_table_of_the_docs_is_its_json_rendered():
    found = set()
    for doc in ('docs/nodes.md', 'docs/reliability.md'):
        for script, path, text in BLOCK.findall((ROOT / doc).read_text(encoding='utf-8')):
            figures = json.loads((ROOT / path).read_text(encoding='utf-8'))
            assert text == _tables(script)(figures), \
                f'{doc}: the tables of {path} are not its JSON rendered by {script}.py'
            assert '+changes' not in figures['commit'], f'{path}: not of a commit'
            found.add(script)
    assert 'bench_nodes' in found, 'no generated table of the soak in the docs'
