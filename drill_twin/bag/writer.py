"""Write a rosbag2 (Jazzy, metadata version 9) bag: ``NAME/metadata.yaml`` + ``NAME/NAME_0.mcap``.

The MCAP file has the ``ros2`` profile, one ros2msg schema per type, one cdr channel per topic
(metadata ``offered_qos_profiles`` and ``topic_type_hash``), chunks of 768 KiB without
compression, all indexes, a Statistics record and a ``rosbag2`` metadata record: rosbag2's
defaults. A chunk is also closed and handed to the OS every FLUSH_WALL_S of wall time and every
second of log time, so a recorder killed with SIGKILL loses at most that (the cost: more, smaller
chunks, each with its index; about 2 % more file at 100 Hz).
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

import time

from ..core.yaml_io import dump_yaml
from mcap.writer import CompressionType, Writer

from .. import __version__
from ..host.outputs import OutputExistsError, check_dir, claim_dir, remove_ours, write_text
from .schema import message_definition

CHUNK_SIZE = 768 * 1024
FLUSH_WALL_S = 0.5       # a chunk is closed and written at least this often (wall time) ...
FLUSH_LOG_NS = 1_000_000_000   # ... and every second of log time: a SIGKILL loses at most that
PARAMETERS_KEY = 'drill_twin.parameters'   # custom_data / MCAP metadata: the nodes' parameters of the run
MISSING_KEY = 'drill_twin.missing_steps'   # custom_data: YAML {topic: its steps not in the bag}
DUPLICATES_KEY = 'drill_twin.duplicates'   # custom_data: YAML {topic: copies of a recorded sample not written}
SCENARIO_KEY = 'drill_twin.scenario'   # custom_data: YAML {name, description, plant_model, duration_s}
SOURCE_KEY = 'drill_twin.source'   # custom_data: what wrote a bag that no recorder recorded


BagExistsError = OutputExistsError   # the bag directory exists already and overwriting was not asked for


def qos_yaml(profiles: list[dict[str, Any]]) -> str:
    return dump_yaml(profiles, sort_keys=False)


@dataclass
class TopicInfo:
    name: str
    type: str
    qos_profiles: list[dict[str, Any]]
    type_hash: str
    count: int = 0


@dataclass
class FileInfo:
    path: str
    start_ns: int = 0
    end_ns: int = 0
    count: int = 0


@dataclass
class BagContents:
    """What a bag holds, for metadata.yaml."""

    files: list[FileInfo]
    topics: list[TopicInfo]
    custom_data: dict[str, str] = field(default_factory=dict)

    def metadata(self) -> dict[str, Any]:
        """metadata.yaml content (version 9), without the top-level key."""
        starts = [f.start_ns for f in self.files if f.count]
        ends = [f.end_ns for f in self.files if f.count]
        start = min(starts) if starts else 0
        end = max(ends) if ends else 0
        return {
            'version': 9,
            'storage_identifier': 'mcap',
            'duration': {'nanoseconds': end - start},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': sum(f.count for f in self.files),
            'topics_with_message_count': [
                {'topic_metadata': {'name': t.name, 'type': t.type, 'serialization_format': 'cdr',
                                    'offered_qos_profiles': t.qos_profiles,
                                    'type_description_hash': t.type_hash},
                 'message_count': t.count} for t in self.topics],
            'compression_format': '',
            'compression_mode': '',
            'relative_file_paths': [f.path for f in self.files],
            'files': [{'path': f.path, 'starting_time': {'nanoseconds_since_epoch': f.start_ns},
                       'duration': {'nanoseconds': f.end_ns - f.start_ns}, 'message_count': f.count}
                      for f in self.files],
            'custom_data': dict(self.custom_data) or None,
            'ros_distro': 'jazzy',
        }

    def metadata_yaml(self) -> str:
        return dump_yaml({'rosbag2_bagfile_information': self.metadata()}, sort_keys=False)

    def serialized_metadata(self) -> str:
        """The ``rosbag2`` MCAP metadata record's value: the same YAML without the top-level key."""
        return dump_yaml(self.metadata(), sort_keys=False)


def bag_files(bag_dir: Path) -> tuple[str, ...]:
    """Every file the project may write into the bag directory ``bag_dir`` (its manifest lists them)."""
    mcap = f'{Path(os.path.abspath(bag_dir)).name}_0.mcap'
    return ('metadata.yaml', mcap, f'{mcap}.tmp', f'{mcap}.orig', 'metadata.yaml.orig')


def prepare_bag_dir_check(bag_dir: Path, overwrite: bool, inputs: Iterable[Path] = ()) -> Path:
    """Raise BagExistsError if ``bag_dir`` holds something and ``overwrite`` is not set, OutputError if it
    is no directory the project created (or an input); returns the checked path."""
    return check_dir(Path(bag_dir), inputs, 'bag', overwrite, bag_files(bag_dir))


def prepare_bag_dir(bag_dir: Path, overwrite: bool) -> Path:
    """Create ``bag_dir`` (refusing an existing non-empty one unless ``overwrite``; then only the project's
    files in it are removed); returns the .mcap path."""
    bag_dir = Path(os.path.abspath(prepare_bag_dir_check(Path(bag_dir), overwrite)))
    if bag_dir.exists():
        remove_ours(bag_dir, bag_files(bag_dir))
    claim_dir(bag_dir, bag_files(bag_dir))
    return bag_dir / f'{bag_dir.name}_0.mcap'


class BagWriter:
    """Writes messages (serialized CDR bytes, unchanged) to a new bag."""

    def __init__(self, bag_dir: Path, overwrite: bool = False, chunk_size: int = CHUNK_SIZE,
                 staging_file: Path | None = None) -> None:
        """A new bag in ``bag_dir``; with ``staging_file`` (``<final>.mcap.tmp``) the MCAP goes there, the
        caller renames it to ``<final>.mcap``, and the directory is taken as it is."""
        self.bag_dir = Path(bag_dir)
        if staging_file is None:
            self.path = prepare_bag_dir(self.bag_dir, overwrite)
            self._stream = open(self.path, 'wb')
        else:
            self.path = staging_file.with_suffix('')
            self._stream = open(staging_file, 'wb')
        self._mcap = Writer(self._stream, chunk_size=chunk_size, compression=CompressionType.NONE)
        self._mcap.start(profile='ros2', library=f'drill_twin {__version__}')
        self._schemas: dict[str, int] = {}
        self.topics: dict[int, TopicInfo] = {}
        self.file = FileInfo(self.path.name)
        self.closed = False
        self._flushed_wall, self._flushed_log = time.monotonic(), 0

    def add_topic(self, name: str, type_name: str, qos_profiles: list[dict[str, Any]]) -> int:
        definition = message_definition(type_name)
        if type_name not in self._schemas:
            self._schemas[type_name] = self._mcap.register_schema(type_name, 'ros2msg', definition.text.encode())
        channel = self._mcap.register_channel(name, 'cdr', self._schemas[type_name], metadata={
            'offered_qos_profiles': qos_yaml(qos_profiles), 'topic_type_hash': definition.type_hash})
        self.topics[channel] = TopicInfo(name, type_name, qos_profiles, definition.type_hash)
        return channel

    def write(self, channel: int, data: bytes, log_time_ns: int, publish_time_ns: int) -> None:
        self._mcap.add_message(channel, log_time=log_time_ns, data=data, publish_time=publish_time_ns, sequence=0)
        now = time.monotonic()
        if now - self._flushed_wall >= FLUSH_WALL_S or log_time_ns - self._flushed_log >= FLUSH_LOG_NS:
            self._mcap.flush()   # close the chunk and hand it to the OS: it survives a SIGKILL
            self._flushed_wall, self._flushed_log = now, log_time_ns
        else:
            self._stream.flush()
        f = self.file
        if f.count == 0 or log_time_ns < f.start_ns:
            f.start_ns = log_time_ns
        if log_time_ns > f.end_ns:
            f.end_ns = log_time_ns
        f.count += 1
        self.topics[channel].count += 1

    def add_metadata(self, name: str, text: str) -> None:
        """An MCAP metadata record ``name`` = {'yaml': text}, written now (repair reads it back)."""
        self._mcap.add_metadata(name, {'yaml': text})
        self._mcap.flush()

    def close(self, custom_data: dict[str, str] | None = None) -> BagContents:
        """Finish the MCAP file (summary, statistics, rosbag2 record) and write metadata.yaml."""
        contents = BagContents([self.file], list(self.topics.values()), dict(custom_data or {}))
        if self.closed:
            return contents
        self._mcap.add_metadata('rosbag2', {'serialized_metadata': contents.serialized_metadata()})
        self._mcap.finish()
        self._stream.close()
        write_text(self.bag_dir / 'metadata.yaml', contents.metadata_yaml())
        self.closed = True
        return contents
