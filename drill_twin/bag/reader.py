"""Read rosbag2 MCAP bags: a bag directory (metadata.yaml + .mcap files) or a single .mcap file.

Every problem is a :class:`BagError` whose message names the file and what is wrong with it:
not a bag, truncated or corrupted (bad CRC, cut mid-chunk), no twin topics, a topic of an
unknown type.
"""
from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

from ..core.yaml_io import YamlError, load_yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader

from .writer import BagContents, FileInfo, TopicInfo  # noqa: F401  (re-exported for repair)
from .errors import BagError  # noqa: F401  (defined there, for the CLI; everything imports it from here)

MAGIC = b'\x89MCAP0\r\n'
KNOWN_TYPES = ('sensor_msgs/msg/JointState', 'std_msgs/msg/Float64', 'rosgraph_msgs/msg/Clock',
               'std_msgs/msg/UInt64')


# what the mcap reader raises on damaged input
READ_ERRORS = (McapError, EOFError, ValueError, OSError, KeyError, IndexError, struct.error, zlib.error)


@dataclass(frozen=True)
class Topic:
    name: str
    type: str
    count: int
    qos_yaml: str


@dataclass(frozen=True)
class Message:
    topic: str
    type: str
    data: bytes
    log_time_ns: int
    publish_time_ns: int


class Bag:
    """An opened bag: its files and topics; :meth:`messages` yields raw messages in log-time order."""

    def __init__(self, path: Path, files: list[Path], topics: dict[str, Topic]) -> None:
        self.path = path
        self.files = files
        self.topics = topics

    def messages(self, topics: set[str] | None = None) -> Iterator[Message]:
        for f in self.files:
            try:
                with open(f, 'rb') as stream:
                    reader = make_reader(stream, validate_crcs=True)
                    for schema, channel, msg in reader.iter_messages(
                            topics=None if topics is None else sorted(topics), log_time_order=True):
                        yield Message(channel.topic, schema.name if schema else '', msg.data, msg.log_time,
                                      msg.publish_time)
            except READ_ERRORS as exc:
                raise BagError(f'{f}: corrupted or truncated MCAP ({_why(exc)}); '
                               'if the recorder was killed, `drill-twin repair` rebuilds it') from None

    def raw_messages(self, topics: set[str]) -> Iterator[tuple[str, int, bytes]]:
        """(topic, log_time_ns, data) in file order: the quick path of :mod:`.fastread`, falling back
        to :meth:`messages` for what it does not read (compressed chunks)."""
        from .fastread import Damaged, Unsupported, iter_messages
        for f in self.files:
            try:
                yield from iter_messages(f, topics)
            except Unsupported:
                for m in Bag(self.path, [f], self.topics).messages(topics):
                    yield m.topic, m.log_time_ns, m.data
            except (Damaged, struct.error) as exc:
                raise BagError(f'{f}: corrupted or truncated MCAP ({exc}); '
                               'if the recorder was killed, `drill-twin repair` rebuilds it') from None

    def find(self, suffix: str) -> Topic | None:
        """The topic whose name ends with ``suffix`` (e.g. '/joint_states')."""
        hits = [t for name, t in self.topics.items() if name.endswith(suffix)]
        return hits[0] if len(hits) == 1 else None


def _why(exc: BaseException) -> str:
    text = str(exc).strip() or type(exc).__name__
    return text.splitlines()[0][:200]


def open_bag(path: str | Path, known_types: tuple[str, ...] | None = KNOWN_TYPES) -> Bag:
    """Open and check a bag; ``known_types`` None accepts any message type."""
    path = Path(path)
    if not path.exists():
        raise BagError(f'{path}: no such file or directory')
    if path.is_dir():
        meta = path / 'metadata.yaml'
        if meta.exists() and not meta.is_file():
            raise BagError(f'{meta}: not a regular file')
        mcaps = sorted(path.glob('*.mcap'))
        if not meta.exists():
            if mcaps:
                raise BagError(f'{path}: no metadata.yaml (was the recorder killed? `drill-twin repair {path}` '
                               'rebuilds it)')
            raise BagError(f'{path}: not a bag (no metadata.yaml and no .mcap file)')
        files = _files_from_metadata(meta)
    elif path.suffix == '.mcap' or path.is_file():
        _regular_file(path)
        files = [path]
    else:
        raise BagError(f'{path}: not a bag')
    topics: dict[str, Topic] = {}
    for f in files:
        for t in _summary_topics(f):
            prev = topics.get(t.name)
            topics[t.name] = t if prev is None else Topic(t.name, t.type, prev.count + t.count, t.qos_yaml)
    if known_types is not None:
        unknown = sorted(f'{t.name} ({t.type})' for t in topics.values() if t.type not in known_types)
        if unknown:
            raise BagError(f"{path}: topic(s) of unknown type: {', '.join(unknown)} (known: {', '.join(known_types)})")
    return Bag(path, files, topics)


def _regular_file(f: Path) -> None:
    """Refuse a bag file that is a directory, FIFO, device or socket (reading a FIFO would wait for ever)."""
    if not f.is_file():
        raise BagError(f'{f}: not a regular file (a directory, FIFO, device or socket), not an MCAP file')


def _files_from_metadata(meta: Path) -> list[Path]:
    try:
        info = load_yaml(meta.read_text())['rosbag2_bagfile_information']
        if info.get('storage_identifier') != 'mcap':
            raise BagError(f"{meta}: storage {info.get('storage_identifier')!r} is not mcap")
        files = [meta.parent / Path(p).name for p in info['relative_file_paths']]
    except BagError:
        raise
    except (OSError, UnicodeDecodeError, YamlError, KeyError, TypeError, AttributeError) as exc:
        raise BagError(f'{meta}: not a rosbag2 metadata file ({_why(exc)})') from None
    missing = [str(f) for f in files if not f.exists()]
    if missing:
        raise BagError(f"{meta}: lists missing file(s) {', '.join(missing)}")
    twice = sorted({f.name for f in files if files.count(f) > 1})
    if twice:
        raise BagError(f"{meta}: lists {', '.join(twice)} more than once")
    for f in files:
        _regular_file(f)
    if not files:
        raise BagError(f'{meta}: lists no files')
    return files


def _summary_topics(f: Path) -> list[Topic]:
    with open(f, 'rb') as stream:
        head = stream.read(len(MAGIC))
        if head != MAGIC:
            raise BagError(f'{f}: not an MCAP file (bad magic)')
        stream.seek(0)
        try:
            summary = make_reader(stream, validate_crcs=True).get_summary()
        except READ_ERRORS as exc:
            raise BagError(f'{f}: corrupted or truncated MCAP ({_why(exc)}); '
                           '`drill-twin repair` rebuilds a bag cut short') from None
    if summary is None:
        raise BagError(f'{f}: truncated MCAP (no summary section; the recorder did not finish it); '
                       '`drill-twin repair` rebuilds it')
    counts = summary.statistics.channel_message_counts if summary.statistics else {}
    out = []
    for cid, ch in summary.channels.items():
        schema = summary.schemas.get(ch.schema_id)
        out.append(Topic(ch.topic, schema.name if schema else '', counts.get(cid, 0),
                         ch.metadata.get('offered_qos_profiles', '')))
    return out
