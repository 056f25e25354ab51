"""The docs' benchmark tables are the committed runs' JSON, rendered (no figure by hand)."""

import importlib.util
import json
from pathlib import Path
import re

ROOT = Path(__file__).resolve().parents[1]
BLOCK = re.compile(r'<!-- generated: benchmarks/bench_nodes\.py --render (\S+) -->\n'
                   r'(.*?)<!-- end generated -->', re.S)


def _bench_nodes():
    spec = importlib.util.spec_from_file_location('bench_nodes',
                                                  ROOT / 'benchmarks' / 'bench_nodes.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_benchmark_table_of_the_docs_is_its_json_rendered():
    tables = _bench_nodes().tables
    found = 0
    for doc in ('docs/nodes.md', 'docs/reliability.md'):
        for path, text in BLOCK.findall((ROOT / doc).read_text(encoding='utf-8')):
            figures = json.loads((ROOT / path).read_text(encoding='utf-8'))
            assert text == tables(figures), f'{doc}: the tables of {path} are not its JSON'
            assert '+changes' not in figures['commit'], f'{path}: not of a commit'
            found += 1
    assert found, 'no generated benchmark table in the docs'
