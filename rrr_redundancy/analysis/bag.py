"""
Reading a rosbag2 bag with MCAP storage, whatever wrote it, as far as it can be read.

:func:`read_bag` takes a bag directory (``metadata.yaml`` and its ``.mcap`` files, as
``ros2 bag record -s mcap`` or :class:`~rrr_redundancy.recording.BagWriter` leave it) or
one ``.mcap`` file. It reads the MCAP records in file order with the `mcap
<https://mcap.dev>`_ library's streaming reader, which needs neither the summary nor the
footer: a file cut off mid-run (its recorder was killed) gives every message before the
cut, and the cut is named in :attr:`Bag.problems`. Messages are kept serialized (CDR),
sorted by receipt time per topic; messages out of order are counted there too.
:meth:`Bag.decoded` decodes a topic with ``mcap_ros2`` from the message definitions the
bag carries. A path that is not such a bag raises :class:`BagError` with one line.
"""

from __future__ import annotations

import dataclasses
import os
from typing import Dict, List, Optional, Tuple

import yaml

from ..recording.topics import root_name
from ..recording.writer import BagError

MCAP_MAGIC = b'\x89MCAP0\r\n'

__all__ = ['Bag', 'BagError', 'read_bag']


@dataclasses.dataclass
class Bag:
    """What a bag holds: serialized messages per topic, and what could not be read."""

    path: str
    files: List[str]
    #: topic -> message type (``pkg/msg/Name``)
    types: Dict[str, str]
    #: topic -> [(receipt time ns, CDR bytes)], sorted by time
    messages: Dict[str, List[Tuple[int, bytes]]]
    #: what could not be read, one sentence each (empty for a complete bag)
    problems: List[str]
    metadata: Optional[dict] = None
    _schemas: Dict[str, Tuple[str, str, bytes]] = dataclasses.field(default_factory=dict)
    _decoded: Dict[str, List[Tuple[int, object]]] = dataclasses.field(default_factory=dict)
    #: the namespace of the suite recorded (``custom_data`` of the recorder, else found from
    #: the topics); the topics are named here as in the root namespace
    namespace: str = '/'

    def count(self, topic: str) -> int:
        """Return the number of messages of ``topic`` (0 when absent)."""
        return len(self.messages.get(topic, ()))

    def decoded(self, topic: str) -> List[Tuple[int, object]]:
        """
        Decode ``topic``: [(receipt time ns, message)], ``[]`` when the bag lacks it.

        Decoded once (a run's analysis asks several times); what cannot be decoded is left
        out and named in :attr:`problems`.
        """
        if topic not in self._decoded:
            self._decoded[topic] = self._decode(topic)
        return self._decoded[topic]

    def _decode(self, topic: str) -> List[Tuple[int, object]]:
        if not self.messages.get(topic):
            return []
        from mcap.records import Schema
        from mcap_ros2.decoder import DecoderFactory
        if topic not in self._schemas:
            self.problems.append(f'{topic}: no message definition in the bag: not decoded')
            return []
        name, encoding, data = self._schemas[topic]
        schema = Schema(id=0, data=data, encoding=encoding, name=name)
        try:
            decode = DecoderFactory().decoder_for('cdr', schema)
        except Exception as exc:  # noqa: B902 - a damaged definition: named, not raised
            decode, encoding = None, f'{encoding} ({exc.__class__.__name__})'
        if decode is None:
            self.problems.append(f'{topic}: schema encoding {encoding!r} cannot be decoded')
            return []
        out = []
        bad = 0
        for t, raw in self.messages[topic]:
            try:
                out.append((t, decode(raw)))
            except Exception:  # noqa: B902 - a damaged message: counted, never a traceback
                bad += 1
        if bad:
            self.problems.append(f'{topic}: {bad} message(s) could not be decoded')
        return out


def _files_of(path: str) -> Tuple[List[str], Optional[dict], List[str]]:
    """Return (the .mcap files, the metadata or None, problems) of a bag path."""
    if not os.path.exists(path):
        raise BagError(f'{path}: no such file or directory')
    problems = []
    if os.path.isfile(path):
        return [path], None, problems
    meta_path = os.path.join(path, 'metadata.yaml')
    metadata = None
    if os.path.exists(meta_path):
        try:
            with open(meta_path, encoding='utf-8') as f:
                metadata = (yaml.safe_load(f) or {}).get('rosbag2_bagfile_information')
        except (OSError, yaml.YAMLError, AttributeError) as exc:
            problems.append(f'metadata.yaml cannot be read ({exc.__class__.__name__}); '
                            f'the .mcap files are read without it')
    else:
        problems.append('no metadata.yaml (the recorder did not close the bag: killed?); '
                        'the .mcap files are read without it')
    storage = (metadata or {}).get('storage_identifier')
    if storage not in (None, 'mcap'):
        raise BagError(f'{path}: storage {storage!r} is not read here; record with '
                       f'`ros2 bag record -s mcap`')
    listed = (metadata or {}).get('relative_file_paths') or []
    found = sorted(f for f in os.listdir(path) if f.endswith('.mcap'))
    names = [f for f in listed if f in found] + [f for f in found if f not in listed]
    for f in listed:
        if f not in found:
            problems.append(f'{f}, listed in metadata.yaml, is missing')
    if not names:
        other = [f for f in os.listdir(path) if f.endswith('.db3')]
        why = 'sqlite3 storage is not read here; record with `ros2 bag record -s mcap`' \
            if other else 'no .mcap file'
        raise BagError(f'{path}: not a bag with MCAP storage ({why})')
    return [os.path.join(path, f) for f in names], metadata, problems


def read_bag(path: str) -> Bag:
    """Read a bag directory or an .mcap file (see the module docstring)."""
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader
    files, metadata, problems = _files_of(path)
    types: Dict[str, str] = {}
    schemas_of: Dict[str, Tuple[str, str, bytes]] = {}
    messages: Dict[str, List[Tuple[int, bytes]]] = {}
    disorder: Dict[str, int] = {}
    for file in files:
        with open(file, 'rb') as f:
            if f.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
                if len(files) == 1:
                    raise BagError(f'{file}: not an MCAP file (a rosbag2 bag with MCAP '
                                   f'storage is expected)')
                problems.append(f'{os.path.basename(file)} is not an MCAP file: skipped')
                continue
            f.seek(0)
            schemas: Dict[int, Schema] = {}
            channels: Dict[int, str] = {}
            n = 0
            try:
                for rec in StreamReader(f, skip_magic=False, emit_chunks=False).records:
                    if isinstance(rec, Schema):
                        schemas[rec.id] = rec
                    elif isinstance(rec, Channel):
                        channels[rec.id] = rec.topic
                        sc = schemas.get(rec.schema_id)
                        if sc is not None:
                            types.setdefault(rec.topic, sc.name)
                            data = sc.data.encode() if isinstance(sc.data, str) else \
                                bytes(sc.data)
                            schemas_of.setdefault(rec.topic, (sc.name, sc.encoding, data))
                    elif isinstance(rec, Message):
                        topic = channels.get(rec.channel_id)
                        if topic is None:
                            continue
                        lst = messages.setdefault(topic, [])
                        if lst and rec.log_time < lst[-1][0]:
                            disorder[topic] = disorder.get(topic, 0) + 1
                        lst.append((int(rec.log_time), bytes(rec.data)))
                        n += 1
            except Exception as exc:  # noqa: B902 - mcap raises several kinds on a cut file
                problems.append(f'{os.path.basename(file)} is cut off after {n} message(s) '
                                f'({exc.__class__.__name__}: the recorder was killed?); '
                                f'the messages before the cut are read')
    for topic, lst in messages.items():
        lst.sort(key=lambda m: m[0])
        if disorder.get(topic):
            problems.append(f'{topic}: {disorder[topic]} message(s) out of order in the '
                            f'file, sorted by receipt time')
    for topic in list(types):
        messages.setdefault(topic, [])
    ns = _namespace_of(metadata, types, problems)
    if ns != '/':                      # the suite's topics named as in the root namespace
        types = {root_name(k, ns): v for k, v in types.items()}
        messages = {root_name(k, ns): v for k, v in messages.items()}
        schemas_of = {root_name(k, ns): v for k, v in schemas_of.items()}
    return Bag(path, files, types, messages, problems, metadata, schemas_of, namespace=ns)


def _namespace_of(metadata: Optional[dict], types: Dict[str, str], problems: List[str]) -> str:
    """
    Return the namespace of the suite a bag recorded.

    The recorder node writes it (``custom_data: namespace``); for a bag of ``ros2 bag
    record``, the prefix of the one ``.../redundancy_manager/state`` topic, if any.
    """
    custom = (metadata or {}).get('custom_data') or {}
    if isinstance(custom, dict) and isinstance(custom.get('namespace'), str):
        return custom['namespace'] or '/'
    state = '/redundancy_manager/state'
    if state in types:
        return '/'
    found = [t[:-len(state)] for t in types if t.endswith(state)]
    if len(found) > 1:
        problems.append(f'the bag holds {len(found)} suites ({", ".join(sorted(found))}): '
                        f'none is read as the run')
    return found[0] if len(found) == 1 else '/'
