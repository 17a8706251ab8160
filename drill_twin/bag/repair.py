"""Rebuild a bag whose recorder died: keep every message up to the last complete chunk.

The damaged file is read front to back (no summary needed), its messages are written again
into a complete MCAP file, and metadata.yaml is rebuilt from them. The damaged original is
kept beside it as ``<name>.mcap.orig``: nothing is thrown away.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml
from mcap.reader import NonSeekingReader
from mcap.records import Metadata
from mcap.stream_reader import StreamReader

from .reader import READ_ERRORS, BagError
from .writer import PARAMETERS_KEY, BagWriter


def _custom_data(path: Path) -> dict[str, str]:
    """The parameter snapshot the recorder wrote into the MCAP file as soon as it had it."""
    found: dict[str, str] = {}
    try:
        with open(path, 'rb') as stream:
            for record in StreamReader(stream, skip_magic=False).records:
                if isinstance(record, Metadata) and record.name == PARAMETERS_KEY:
                    found[PARAMETERS_KEY] = record.metadata.get('yaml', '')
    except READ_ERRORS:
        pass
    return found


@dataclass(frozen=True)
class RepairResult:
    bag_dir: Path
    messages: int
    per_topic: dict[str, int]
    stopped_at: str   # '' when the file read to its end


def repair_bag(path: str | Path) -> RepairResult:
    """Repair the bag directory ``path`` (or the directory of a .mcap file)."""
    path = Path(path)
    bag_dir = path.parent if path.suffix == '.mcap' else path
    mcaps = sorted(p for p in bag_dir.glob('*.mcap')) if bag_dir.is_dir() else []
    if not mcaps:
        raise BagError(f'{path}: no .mcap file to repair')
    if len(mcaps) > 1:
        raise BagError(f"{bag_dir}: more than one .mcap file ({', '.join(p.name for p in mcaps)}); repair one")
    original = mcaps[0]
    backup = original.with_name(original.name + '.orig')
    if backup.exists():
        raise BagError(f'{backup}: exists from an earlier repair; move it away first')
    staging = original.with_name(original.name + '.tmp')
    stopped = ''
    count = 0
    channels: dict[int, int] = {}
    original.rename(backup)
    try:
        writer = BagWriter(bag_dir, staging_file=staging)
        with open(backup, 'rb') as stream:
            reader = NonSeekingReader(stream, validate_crcs=True)
            try:
                for schema, channel, msg in reader.iter_messages(log_time_order=False):
                    if channel.id not in channels:
                        qos = yaml.safe_load(channel.metadata.get('offered_qos_profiles', '') or '[]') or []
                        channels[channel.id] = writer.add_topic(channel.topic, schema.name, qos)
                    writer.write(channels[channel.id], msg.data, msg.log_time, msg.publish_time)
                    count += 1
            except READ_ERRORS as exc:
                stopped = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        if count == 0 and stopped:
            raise BagError(f'{original}: nothing to recover, not a readable MCAP file ({stopped})')
        contents = writer.close(_custom_data(backup))
    except BaseException:
        staging.unlink(missing_ok=True)
        backup.rename(original)
        raise
    staging.rename(original)
    return RepairResult(bag_dir, count, {t.name: t.count for t in contents.topics}, stopped)
