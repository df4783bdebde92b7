"""Crash-safe rosbag2 bags: a chunked MCAP writer, and the recovery of an unfinished bag.

The writer (`ChunkedMcapBag`) writes MCAP with the `mcap` library in the layout rosbag2
(Jazzy, storage version 9) writes: profile "ros2", one schema per type (encoding
"ros2msg", the message definition text rosbags' typestore generates), channels with
message encoding "cdr" and their `offered_qos_profiles` (a YAML string) as metadata, a
"rosbag2" metadata record, a summary, then `metadata.yaml` beside the file.

Crash safety: a chunk is closed and handed to the OS (written, flushed) once it holds
`chunk_bytes` (1 MiB), or before a message that would make it span `chunk_span_ns` of
bag time (1 s simulated), or once it has been open `chunk_wall_s` (1 s of wall time, also
checked by `tick` without messages), whichever comes first; with `fsync` it is also
forced to the disk.  So a recorder killed with -9 loses at
most the open chunk; the file on disk is a valid MCAP prefix without summary and footer,
and `metadata.yaml` is missing (it is written last, at close).

`recover_bag` rebuilds such a bag, as `ros2 bag reindex` does: it reads every complete
record of the file, writes a complete MCAP with summary and `metadata.yaml`, verifies it,
and only then removes the original (kept as `<file>.mcap.unfinished` until then, or for
good with keep_original).  A chunk whose CRC or structure fails is skipped and reading
resynchronises on the next intact chunk (the report counts what was skipped, by the
chunk's message index); a torn or corrupt record with no intact chunk after it ends the
reading (a killed writer's tail).  A bag with a footer and `metadata.yaml` is only called
complete when every chunk's CRC holds and `metadata.yaml` parses and agrees with the file.
For sqlite3 bags it rebuilds `metadata.yaml` from the committed rows of the `.db3`.
"""

from __future__ import annotations

import io
import os
import re
import sqlite3
import struct
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from mcap.data_stream import ReadDataStream
from mcap.exceptions import EndOfFile
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, DataEnd, Footer, Message, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap.writer import CompressionType, Writer
from rosbags.interfaces import Qos
from rosbags.rosbag2.metadata import dump_qos_v9, parse_qos

MCAP_MAGIC = b"\x89MCAP0\r\n"
OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK, OP_DATA_END = 1, 2, 3, 4, 5, 6, 15
OP_MESSAGE_INDEX = 7
LIBRARY = "ship_bringup (mcap python)"
NS_PER_S = 1_000_000_000
UNFINISHED = ".unfinished"


class BagError(Exception):
    """A bag cannot be written or recovered; the message names the bag and the cause."""


def qos_yaml(profiles: Sequence[Qos]) -> str:
    """offered_qos_profiles as the YAML string rosbag2 (version 9) puts in an MCAP channel."""
    return yaml.safe_dump(dump_qos_v9(list(profiles)), sort_keys=False) if profiles else ""


def bag_metadata(
    storage: str,
    files: list[str],
    topics: list[dict],
    counts: list[int],
    start_ns: int,
    end_ns: int,
    custom_data: dict[str, str] | None = None,
) -> dict:
    """metadata.yaml as rosbag2 Jazzy (version 9) writes it.

    topics: dicts with name, type, offered_qos_profiles (list of Qos), type_description_hash;
    custom_data: rosbag2's free key-value strings (None: none).
    """
    total = sum(counts)
    start = start_ns if total else 0
    duration = max(0, end_ns - start_ns) if total else 0
    return {
        "rosbag2_bagfile_information": {
            "version": 9,
            "storage_identifier": storage,
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": total,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": t["name"],
                        "type": t["type"],
                        "serialization_format": "cdr",
                        "offered_qos_profiles": dump_qos_v9(list(t["offered_qos_profiles"])),
                        "type_description_hash": t["type_description_hash"],
                    },
                    "message_count": n,
                }
                for t, n in zip(topics, counts, strict=True)
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": files,
            "files": [
                {
                    "path": f,
                    "starting_time": {"nanoseconds_since_epoch": start},
                    "duration": {"nanoseconds": duration},
                    "message_count": total,
                }
                for f in files
            ],
            "custom_data": custom_data or None,
            "ros_distro": ROS_DISTRO,
        }
    }


ROS_DISTRO = "jazzy"


def rosbag2_record(serialized_metadata: str) -> dict[str, str]:
    """The MCAP "rosbag2" metadata record, as rosbag2's MCAP storage writes it at close."""
    return {"serialized_metadata": serialized_metadata, "ROS_DISTRO": ROS_DISTRO}


def write_metadata_yaml(bag_dir: Path, metadata: dict) -> Path:
    """Write metadata.yaml through a temporary file and a rename: it is whole or absent."""
    path = bag_dir / "metadata.yaml"
    tmp = path.with_suffix(".yaml.tmp")
    tmp.write_text(yaml.safe_dump(metadata, sort_keys=False))
    os.replace(tmp, path)
    return path


@dataclass
class _Topic:
    name: str
    type: str
    offered_qos_profiles: list[Qos]
    type_description_hash: str
    channel_id: int
    count: int = 0

    def as_dict(self) -> dict:
        return {
            "name": self.name,
            "type": self.type,
            "offered_qos_profiles": self.offered_qos_profiles,
            "type_description_hash": self.type_description_hash,
        }


class ChunkedMcapBag:
    """A rosbag2 MCAP bag written chunk by chunk, each chunk on disk within a bound (module doc)."""

    def __init__(
        self,
        bag_dir: Path,
        typestore,
        chunk_bytes: int = 1 << 20,
        chunk_span_ns: int = NS_PER_S,
        chunk_wall_s: float = 1.0,
        fsync: bool = False,
    ) -> None:
        self.bag_dir = Path(bag_dir)
        if self.bag_dir.exists():
            raise BagError(f"bag {self.bag_dir}: exists; a bag is never overwritten")
        self.bag_dir.mkdir(parents=True)
        self.path = self.bag_dir / f"{self.bag_dir.name}_0.mcap"  # rosbag2's file name
        self.typestore = typestore
        self.chunk_bytes, self.chunk_span_ns, self.chunk_wall_s = chunk_bytes, chunk_span_ns, chunk_wall_s
        self.fsync = fsync
        self.topics: list[_Topic] = []
        self.schemas: dict[str, int] = {}
        self.start_ns, self.end_ns = 2**63 - 1, 0
        self.chunks_written = 0
        self.custom_data: dict[str, str] = {}  # metadata.yaml's custom_data, written at close
        self.flush_seconds = 0.0  # wall time spent handing chunks to the OS (and fsync)
        self.failed: BaseException | None = None
        self._open_chunk: tuple[float, int, int] | None = None  # (wall opened, first stamp, bytes)
        self._file = open(self.path, "xb")  # noqa: SIM115 (closed in close)
        # the writer's own size bound is off: this class closes chunks (size, span, wall time)
        self._mcap = Writer(self._file, chunk_size=2**62, compression=CompressionType.NONE)
        self._guard(lambda: self._mcap.start(profile="ros2", library=LIBRARY))
        self._guard(self._file.flush)

    def _guard(self, action):
        if self.failed is not None:
            raise BagError(f"bag {self.path}: not writable after an earlier error ({self.failed})")
        try:
            return action()
        except OSError as exc:
            self.failed = exc
            raise BagError(f"bag {self.path}: cannot write: {exc.strerror or exc}") from exc

    def add_connection(self, topic: str, msgtype: str, offered_qos_profiles: Sequence[Qos] = ()) -> _Topic:
        if msgtype not in self.schemas:
            msgdef, _ = self.typestore.generate_msgdef(msgtype, ros_version=2)
            self.schemas[msgtype] = self._guard(
                lambda: self._mcap.register_schema(msgtype, "ros2msg", msgdef.encode())
            )
        profiles = list(offered_qos_profiles)
        type_hash = self.typestore.hash_rihs01(msgtype)
        # the channel's metadata as rosbag2 Jazzy's MCAP storage writes it (`ros2 bag reindex`
        # takes the type hash from here)
        metadata = {"offered_qos_profiles": qos_yaml(profiles), "topic_type_hash": type_hash}
        channel_id = self._guard(
            lambda: self._mcap.register_channel(topic, "cdr", self.schemas[msgtype], metadata)
        )
        entry = _Topic(topic, msgtype, profiles, type_hash, channel_id)
        self.topics.append(entry)
        return entry

    def write(self, topic: _Topic, stamp_ns: int, raw: bytes) -> None:
        """Add a message; raises BagError on an I/O error.

        The bounds are checked before the message is added: a message that would take the
        open chunk past its span (or that comes when it is full or old) starts a new one,
        so messages of one stamp written together (odometry and its /tf) share a chunk.
        """
        if self._open_chunk is not None:
            opened, first, size = self._open_chunk
            if (
                size >= self.chunk_bytes
                or abs(stamp_ns - first) >= self.chunk_span_ns
                or time.monotonic() - opened >= self.chunk_wall_s
            ):
                self.flush()
        self._guard(lambda: self._mcap.add_message(topic.channel_id, stamp_ns, raw, stamp_ns))
        topic.count += 1
        self.start_ns, self.end_ns = min(self.start_ns, stamp_ns), max(self.end_ns, stamp_ns)
        if self._open_chunk is None:
            self._open_chunk = (time.monotonic(), stamp_ns, 0)
        opened, first, size = self._open_chunk
        self._open_chunk = (opened, first, size + len(raw) + 31)  # the record: opcode, length, 22 bytes

    def tick(self) -> None:
        """Close the open chunk if it is older than chunk_wall_s (call it from a timer)."""
        if self._open_chunk is not None and time.monotonic() - self._open_chunk[0] >= self.chunk_wall_s:
            self.flush()

    def flush(self) -> None:
        """Close the open chunk and hand it to the OS (and the disk, with fsync)."""
        if self._open_chunk is None:
            return
        started = time.perf_counter()
        self._guard(self._mcap.flush)
        if self.fsync:
            self._guard(lambda: os.fsync(self._file.fileno()))
        self._open_chunk = None
        self.chunks_written += 1
        self.flush_seconds += time.perf_counter() - started

    def metadata(self) -> dict:
        return bag_metadata(
            "mcap",
            [self.path.name],
            [t.as_dict() for t in self.topics],
            [t.count for t in self.topics],
            self.start_ns,
            self.end_ns,
            self.custom_data,
        )

    def close(self) -> None:
        """Summary, footer, metadata.yaml.  After a write error: only close the file (recover it)."""
        if self._file.closed:
            return
        if self.failed is not None:
            try:
                self._file.close()
            except OSError:
                pass  # the buffered tail cannot be written either; what is on disk is recoverable
            return
        try:
            metadata = self.metadata()
            info = yaml.safe_dump(metadata["rosbag2_bagfile_information"], sort_keys=False)
            self._guard(lambda: self._mcap.add_metadata("rosbag2", rosbag2_record(info)))
            self._guard(self._mcap.finish)
            self._guard(self._file.flush)
            if self.fsync:
                self._guard(lambda: os.fsync(self._file.fileno()))
            self._guard(lambda: write_metadata_yaml(self.bag_dir, metadata))
        finally:
            try:
                self._file.close()
            except OSError:
                pass


# ---------------------------------------------------------------------------------------
# Recovery


@dataclass
class Skipped:
    """A stretch of the file that was left out, reading going on at the next intact chunk."""

    offset: int  # byte of the record that failed
    size: int  # bytes left out, up to the next intact chunk
    messages: int | None  # of the chunk, by its message index records (None: they cannot be read)
    why: str
    chunk: bool = True  # a chunk record (else another record: an index, metadata)


@dataclass
class RecoveryReport:
    bag: Path
    storage: str
    already_complete: bool = False
    messages: dict[str, int] = field(default_factory=dict)  # topic -> messages recovered
    start_ns: int = 0
    end_ns: int = 0
    bytes_on_disk: int = 0
    bytes_dropped: int = 0  # the torn or corrupt tail and the skipped chunks that were left out
    stopped_at: str = ""  # why reading stopped before the end of the file, if it did
    original: Path | None = None  # the unfinished file, if kept
    seconds: float = 0.0
    skipped: list[Skipped] = field(default_factory=list)  # corrupt records read past
    unattributed: int = 0  # messages of intact chunks whose channel record was lost with a chunk
    salvaged: list[str] = field(default_factory=list)  # topics whose channel came from a corrupt chunk
    rebuilt_because: str = ""  # why a bag with a footer and metadata.yaml was not complete

    @property
    def total(self) -> int:
        return sum(self.messages.values())

    def summary(self) -> str:
        if self.already_complete:
            return f"bag {self.bag}: already complete ({self.total} messages), nothing to recover"
        span = (self.end_ns - self.start_ns) / NS_PER_S if self.total else 0.0
        lines = [
            f"bag {self.bag} ({self.storage}): recovered {self.total} messages, bag time "
            f"{self.start_ns / NS_PER_S:.3f} .. {self.end_ns / NS_PER_S:.3f} s ({span:.3f} s), "
            f"{self.bytes_dropped} of {self.bytes_on_disk} bytes dropped"
            + (f" ({self.stopped_at})" if self.stopped_at else "")
            + f", in {self.seconds:.2f} s"
        ]
        if self.rebuilt_because:
            lines.append(f"  rebuilt although it has a footer and metadata.yaml: {self.rebuilt_because}")
        chunks = [s for s in self.skipped if s.chunk]
        if chunks:
            known = [s.messages for s in chunks if s.messages is not None]
            lost = f"{sum(known)} messages" if len(known) == len(chunks) else "messages: not all known"
            lines.append(
                f"  skipped {len(chunks)} corrupt chunk{'s' if len(chunks) > 1 else ''} "
                f"({lost} by their message index, {sum(s.size for s in chunks)} bytes); "
                "every later intact chunk is kept"
            )
        lines += [
            f"    at byte {s.offset}: {s.why} ({s.size} bytes"
            + (f", {s.messages} messages)" if s.messages is not None else ")")
            for s in self.skipped
        ]
        if self.salvaged:
            lines.append(
                f"  {len(self.salvaged)} channel records read from a corrupt chunk (each checked: its "
                f"schema is the ROS type store's): {', '.join(self.salvaged)}"
            )
        if self.unattributed:
            lines.append(
                f"  {self.unattributed} messages of intact chunks left out: their channel record was in a "
                "skipped chunk"
            )
        lines += [f"  {topic}: {n}" for topic, n in self.messages.items()]
        if self.original is not None:
            lines.append(f"  the unfinished original is kept as {self.original}")
        return "\n".join(lines)


def recover_bag(bag_dir: Path, keep_original: bool = False) -> RecoveryReport:
    """Rebuild an unfinished bag in place from what is on disk; see the module doc.

    Raises BagError naming the bag and what is wrong when there is nothing to recover from.
    """
    started = time.perf_counter()
    bag_dir = Path(bag_dir)
    if not bag_dir.is_dir():
        raise BagError(f"bag {bag_dir}: no such bag folder")
    unfinished = sorted(bag_dir.glob(f"*.mcap{UNFINISHED}"))
    mcaps = sorted(bag_dir.glob("*.mcap"))
    db3s = sorted(bag_dir.glob("*.db3"))
    if unfinished or mcaps:
        report = _recover_mcap(bag_dir, unfinished, mcaps, keep_original)
    elif db3s:
        report = _recover_sqlite3(bag_dir, db3s)
    else:
        raise BagError(f"bag {bag_dir}: no .mcap or .db3 file in it")
    report.seconds = time.perf_counter() - started
    return report


def _is_complete_mcap(path: Path) -> bool:
    size = path.stat().st_size
    if size < 8 + 37:
        return False
    with open(path, "rb") as f:
        f.seek(-(37 + 0), os.SEEK_END)
        tail = f.read()
    return tail.endswith(MCAP_MAGIC) and tail[0] == OP_FOOTER


def _why_not_complete(target: Path, bag_dir: Path) -> str | None:
    """None for a whole bag; else why not.  A footer is not enough: a flipped byte in a chunk or a
    garbage metadata.yaml leaves it in place, and `analyze` fails on them later."""
    scan = _scan_mcap(target.read_bytes(), target)
    if scan.skipped:
        first = scan.skipped[0]
        return f"a corrupt {'chunk' if first.chunk else 'record'} at byte {first.offset}"
    if scan.stopped:
        return scan.stopped
    counts: dict[str, int] = {}
    for m in scan.messages:
        topic = scan.channels[m.channel_id].topic
        counts[topic] = counts.get(topic, 0) + 1
    where = f"{bag_dir / 'metadata.yaml'}"
    try:
        info = yaml.safe_load((bag_dir / "metadata.yaml").read_text(encoding="utf-8"))
        info = info["rosbag2_bagfile_information"]
        files = list(info["relative_file_paths"])
        total = int(info["message_count"])
        topics = info["topics_with_message_count"]
        listed = {t["topic_metadata"]["name"]: int(t["message_count"]) for t in topics}
    except (OSError, UnicodeDecodeError, yaml.YAMLError, TypeError, KeyError, ValueError) as exc:
        return f"{where}: not a rosbag2 metadata file ({type(exc).__name__}: {' '.join(str(exc).split())})"
    if files != [target.name]:
        return f"{where}: lists the files {files}, not {target.name}"
    if total != len(scan.messages) or {t: n for t, n in listed.items() if n} != counts:
        return f"{where}: says {total} messages, {target.name} holds {len(scan.messages)} (or other topics)"
    return None


def _recover_mcap(bag_dir: Path, unfinished: list[Path], mcaps: list[Path], keep: bool) -> RecoveryReport:
    if len(unfinished) + len(mcaps) > 1 and not (len(unfinished) == 1 and len(mcaps) <= 1):
        raise BagError(f"bag {bag_dir}: more than one MCAP file; recovery handles single-file bags")
    target = mcaps[0] if mcaps else unfinished[0].with_name(unfinished[0].name[: -len(UNFINISHED)])
    rebuilt_because = ""
    if target.exists() and (bag_dir / "metadata.yaml").exists() and _is_complete_mcap(target):
        rebuilt_because = _why_not_complete(target, bag_dir) or ""
        if not rebuilt_because:
            report = RecoveryReport(bag_dir, "mcap", already_complete=True)
            with open(target, "rb") as f:
                summary = make_reader(f).get_summary()
            if summary is not None and summary.statistics is not None:
                for cid, n in sorted(summary.statistics.channel_message_counts.items()):
                    report.messages[summary.channels[cid].topic] = n
            return report
    source = target.with_name(target.name + UNFINISHED)
    if not unfinished:  # else an earlier recovery was interrupted: its source is the original
        os.replace(target, source)  # the original is never overwritten: it moves aside first
    data = source.read_bytes()
    report = RecoveryReport(bag_dir, "mcap", bytes_on_disk=len(data), rebuilt_because=rebuilt_because)
    scan = _scan_mcap(data, source)
    schemas, channels, messages = scan.schemas, scan.channels, scan.messages
    report.stopped_at, report.skipped, report.unattributed = scan.stopped, scan.skipped, scan.unattributed
    report.salvaged = scan.salvaged
    report.bytes_dropped = len(data) - scan.valid_end + sum(s.size for s in scan.skipped)

    # topics: every channel read, in the order of their ids; counts from the messages kept
    counts: dict[int, int] = dict.fromkeys(channels, 0)
    for m in messages:
        counts[m.channel_id] += 1
    tmp = target.with_name(target.name + ".tmp")
    new_ids: dict[int, int] = {}
    new_schemas: dict[int, int] = {}
    with open(tmp, "wb") as f:
        writer = Writer(f, compression=CompressionType.NONE)
        writer.start(profile="ros2", library=LIBRARY)
        for cid, channel in sorted(channels.items()):
            schema = schemas[channel.schema_id]
            if channel.schema_id not in new_schemas:
                new_schemas[channel.schema_id] = writer.register_schema(
                    schema.name, schema.encoding, schema.data
                )
            new_ids[cid] = writer.register_channel(
                channel.topic, channel.message_encoding, new_schemas[channel.schema_id], channel.metadata
            )
        for m in messages:
            writer.add_message(new_ids[m.channel_id], m.log_time, m.data, m.publish_time, m.sequence)
        topics = [
            {
                "name": c.topic,
                "type": schemas[c.schema_id].name,
                "offered_qos_profiles": parse_qos(c.metadata.get("offered_qos_profiles", "")),
                "type_description_hash": _type_hash(schemas[c.schema_id].name),
            }
            for _, c in sorted(channels.items())
        ]
        stamps = [m.log_time for m in messages]
        metadata = bag_metadata(
            "mcap",
            [target.name],
            topics,
            [counts[cid] for cid in sorted(channels)],
            min(stamps, default=0),
            max(stamps, default=0),
        )
        info = yaml.safe_dump(metadata["rosbag2_bagfile_information"], sort_keys=False)
        writer.add_metadata("rosbag2", rosbag2_record(info))
        writer.finish()
        f.flush()
        os.fsync(f.fileno())
    _verify(tmp, len(messages), bag_dir)
    os.replace(tmp, target)
    write_metadata_yaml(bag_dir, metadata)
    if keep:
        report.original = source
    else:
        source.unlink()
    report.messages = {c.topic: counts[cid] for cid, c in sorted(channels.items())}
    report.start_ns, report.end_ns = min(stamps, default=0), max(stamps, default=0)
    return report


def _type_hash(msgtype: str) -> str:
    from rosbags.typesys import Stores, get_typestore

    try:
        return get_typestore(Stores.ROS2_JAZZY).hash_rihs01(msgtype)
    except Exception:  # a type the store does not know: rosbag2 leaves the hash empty then
        return ""


@dataclass
class _Scan:
    schemas: dict[int, Schema]
    channels: dict[int, Channel]
    messages: list[Message]
    valid_end: int  # the end of the last record read (the file's end once DataEnd or the footer is read)
    stopped: str  # why reading stopped before the end of the file, if it did
    skipped: list[Skipped]
    unattributed: int  # messages whose channel is known neither from the file's records nor its summary
    salvaged: list[str]  # topics whose channel record was read from a corrupt chunk (checked)


def _chunk_at(data: bytes, pos: int, need_crc: bool = False) -> list | None:
    """The records of the chunk record at pos, or None if it is not one whose structure and CRC hold.

    Its own lengths (compression, records) must add up to its record length; need_crc (when
    looking for the next chunk past a corrupt one) also refuses a chunk without a CRC, so
    that no stretch of message bytes is taken for a chunk.
    """
    n = len(data)
    if pos + 9 + 40 > n or data[pos] != OP_CHUNK:
        return None
    (length,) = struct.unpack_from("<Q", data, pos + 1)
    end = pos + 9 + length
    if end > n:
        return None
    start_ns, end_ns, size, crc, name_length = struct.unpack_from("<QQQII", data, pos + 9)
    q = pos + 9 + 32 + name_length
    if q + 8 > end or (need_crc and crc == 0):
        return None
    (records_length,) = struct.unpack_from("<Q", data, q)
    if q + 8 + records_length != end:
        return None
    try:
        compression = data[pos + 41 : pos + 41 + name_length].decode()
        chunk = Chunk(
            compression=compression,
            data=data[q + 8 : end],
            message_end_time=end_ns,
            message_start_time=start_ns,
            uncompressed_crc=crc,
            uncompressed_size=size,
        )
        return breakup_chunk(chunk, validate_crc=True)
    except Exception:  # a CRC mismatch, a record that does not parse, an unknown compression
        return None


def _chunk_fault(data: bytes, pos: int) -> str:
    """Why the chunk record at pos does not read, in words."""
    n = len(data)
    (length,) = struct.unpack_from("<Q", data, pos + 1)
    if pos + 9 + length > n:
        return f"its record length {length} goes past the end of the file"
    try:
        stream = StreamReader(io.BytesIO(data[pos : pos + 9 + length]), skip_magic=True, emit_chunks=True)
        record = next(stream.records)
        breakup_chunk(record, validate_crc=True)
    except Exception as exc:
        return f"{type(exc).__name__}: {' '.join(str(exc).split())}"
    return "its lengths do not add up to its record length"


def _next_chunk(data: bytes, start: int) -> int | None:
    """The offset of the next intact chunk record (structure and CRC) from start on, if any."""
    pos = data.find(bytes([OP_CHUNK]), start)
    while pos != -1:
        if _chunk_at(data, pos, need_crc=True) is not None:
            return pos
        pos = data.find(bytes([OP_CHUNK]), pos + 1)
    return None


def _indexed_messages(data: bytes, pos: int, limit: int) -> int | None:
    """The messages of the (corrupt) chunk at pos by the message index records after it, None if
    they cannot be read: its own lengths (they may be what is corrupt) must lead to them and
    they must end at limit, the next intact chunk."""
    if pos + 9 + 32 > limit:
        return None
    (name_length,) = struct.unpack_from("<I", data, pos + 9 + 28)
    q = pos + 9 + 32 + name_length
    if q + 8 > limit:
        return None
    (records_length,) = struct.unpack_from("<Q", data, q)
    p, count = q + 8 + records_length, 0
    while p + 9 + 6 <= limit and data[p] == OP_MESSAGE_INDEX:
        (length,) = struct.unpack_from("<Q", data, p + 1)
        (entries,) = struct.unpack_from("<I", data, p + 9 + 2)
        count += entries // 16
        p += 9 + length
    return count if p == limit else None


ROS_TOPIC = re.compile(r"(/[A-Za-z_][A-Za-z0-9_]*)+")


def _definitions_in(data: bytes, pos: int) -> tuple[dict[int, Schema], dict[int, Channel]]:
    """The schema and channel records at the start of the (corrupt, uncompressed) chunk at pos,
    read one by one without its CRC, up to the first that does not parse.  The recorder
    writes every definition into its first chunk, so a flipped byte there would otherwise
    orphan every later message; they are used only as checked by _trusted."""
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    try:
        (name_length,) = struct.unpack_from("<I", data, pos + 9 + 28)
        if data[pos + 41 : pos + 41 + name_length] != b"":
            return schemas, channels  # a compressed chunk: nothing to read without its CRC
        q = pos + 9 + 32 + name_length
        (records_length,) = struct.unpack_from("<Q", data, q)
        p, end = q + 8, min(q + 8 + records_length, len(data))
        while p + 9 <= end and data[p] in (OP_SCHEMA, OP_CHANNEL, OP_MESSAGE):
            opcode = data[p]
            (length,) = struct.unpack_from("<Q", data, p + 1)
            if p + 9 + length > end:
                break
            stream = ReadDataStream(io.BytesIO(data[p + 9 : p + 9 + length]))
            if opcode == OP_SCHEMA:
                schema = Schema.read(stream)
                schemas[schema.id] = schema
            elif opcode == OP_CHANNEL:
                channel = Channel.read(stream)
                channels[channel.id] = channel
            p += 9 + length
    except Exception:  # the corruption itself: what was read before it is kept
        pass
    return schemas, channels


def _trusted(channel: Channel, schema: Schema | None) -> bool:
    """A channel read from a corrupt chunk is used only if nothing in it can be the flipped byte's
    work: a ROS topic name, CDR, a schema whose text is the one the ROS type store generates
    for its type (as ChunkedMcapBag writes it), QoS metadata that parses."""
    if schema is None or channel.message_encoding != "cdr" or schema.encoding != "ros2msg":
        return False
    if not ROS_TOPIC.fullmatch(channel.topic) or set(channel.metadata) - {
        "offered_qos_profiles",
        "topic_type_hash",
    }:
        return False
    if channel.metadata.get("topic_type_hash", _type_hash(schema.name)) != _type_hash(schema.name):
        return False
    try:
        from rosbags.typesys import Stores, get_typestore

        msgdef, _ = get_typestore(Stores.ROS2_JAZZY).generate_msgdef(schema.name, ros_version=2)
        parse_qos(channel.metadata.get("offered_qos_profiles", ""))
    except Exception:  # a type the store does not know, or QoS that do not parse
        return False
    return schema.data == msgdef.encode()


def _summary_of(data: bytes):
    """The summary section of a file with a footer (its schemas and channels), else None."""
    if not (data.endswith(MCAP_MAGIC) and len(data) >= 8 + 37 and data[-37] == OP_FOOTER):
        return None
    try:
        return make_reader(io.BytesIO(data)).get_summary()
    except Exception:  # a corrupt summary: recovery goes on with what the data section holds
        return None


def _scan_mcap(data: bytes, source: Path) -> _Scan:
    """Every schema, channel and message of the intact records of data, in file order.

    A corrupt record (a chunk whose CRC or structure fails) is skipped when an intact chunk
    follows it: reading resynchronises on the next chunk's opcode.  A corrupt or torn record
    with no intact chunk after it ends the reading (the tail of a killed writer).  Channels
    and schemas whose records were in a skipped chunk come from the file's summary, if it has
    one.
    """
    if not data.startswith(MCAP_MAGIC):
        raise BagError(f"bag file {source}: not an MCAP file (no magic at its start)")
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    summary = _summary_of(data)
    if summary is not None:
        schemas |= summary.schemas
        channels |= summary.channels
    messages: list[Message] = []
    skipped: list[Skipped] = []
    orphans: list[Message] = []  # of channels not (yet) known
    found_schemas: dict[int, Schema] = {}  # read from corrupt chunks, used only if needed and trusted
    found_channels: dict[int, Channel] = {}
    pos = valid_end = len(MCAP_MAGIC)
    stopped = ""
    first = True
    while True:
        if pos == len(data):
            stopped = "the file ends without summary and footer"
            break
        if pos + 9 > len(data):
            stopped = f"torn record header at byte {pos}"
            break
        opcode = data[pos]
        (length,) = struct.unpack_from("<Q", data, pos + 1)
        end = pos + 9 + length
        if first and opcode != OP_HEADER:
            raise BagError(f"bag file {source}: the first record is not an MCAP header")
        first = False
        record = None
        inner = None
        fault = ""
        if opcode == OP_CHUNK:
            inner = _chunk_at(data, pos)
            if inner is None:
                fault = _chunk_fault(data, pos)
        elif end > len(data):
            fault = "torn"
        else:
            try:
                records = StreamReader(io.BytesIO(data[pos:end]), skip_magic=True, emit_chunks=True).records
                try:
                    record = next(records)
                except EndOfFile:  # a record type the reader skips (none of ours)
                    record = None
                inner = [record]
            except Exception as exc:
                fault = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
        if inner is None:
            resume = _next_chunk(data, pos + 1)
            if resume is None:  # nothing intact after it: the torn or corrupt tail is dropped
                kind = "torn" if end > len(data) else "corrupt"
                stopped = f"{kind} record (opcode 0x{opcode:02x}) at byte {pos}" + (
                    f": {fault}" if kind == "corrupt" else ""
                )
                break
            chunk = opcode == OP_CHUNK
            count = _indexed_messages(data, pos, resume) if chunk else 0
            if chunk:
                more_schemas, more_channels = _definitions_in(data, pos)
                found_schemas |= more_schemas
                found_channels |= more_channels
            skipped.append(Skipped(pos, resume - pos, count, fault or "corrupt", chunk))
            pos = valid_end = resume
            continue
        for r in inner:
            if isinstance(r, Schema):
                schemas[r.id] = r
            elif isinstance(r, Channel):
                channels[r.id] = r
            elif isinstance(r, Message):
                (messages if r.channel_id in channels else orphans).append(r)
        pos = valid_end = end
        if isinstance(record, (DataEnd, Footer)):  # the data section is whole: the rest is summary
            valid_end = len(data)
            stopped = ""
            break
    salvaged: list[str] = []
    for cid in sorted({m.channel_id for m in orphans}):
        channel = found_channels.get(cid)
        if channel is not None and _trusted(channel, found_schemas.get(channel.schema_id)):
            if channel.schema_id not in schemas:
                schemas[channel.schema_id] = found_schemas[channel.schema_id]
            channels[cid] = channel
            salvaged.append(channel.topic)
    messages += [m for m in orphans if m.channel_id in channels]
    unattributed = sum(1 for m in orphans if m.channel_id not in channels)
    missing = {c.schema_id for c in channels.values()} - set(schemas)
    if missing:
        raise BagError(f"bag file {source}: channels refer to schema(s) {sorted(missing)} that are not in it")
    messages.sort(key=lambda m: m.log_time)  # chunks in file order, stable within a stamp
    return _Scan(schemas, channels, messages, valid_end, stopped, skipped, unattributed, salvaged)


def _verify(path: Path, expected: int, bag_dir: Path) -> None:
    """Read the rebuilt file back with the mcap library: summary present, every message there."""
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        count = sum(1 for _ in reader.iter_messages())
    if (
        summary is None
        or summary.statistics is None
        or count != expected
        or (summary.statistics.message_count != expected)
    ):
        raise BagError(
            f"bag {bag_dir}: the rebuilt file {path} did not verify ({count} of {expected} messages)"
        )


def _recover_sqlite3(bag_dir: Path, db3s: list[Path]) -> RecoveryReport:
    """metadata.yaml from the committed rows of the .db3 file(s): sqlite rolls back the rest."""
    report = RecoveryReport(bag_dir, "sqlite3")
    if (bag_dir / "metadata.yaml").exists():
        report.already_complete = True
    topics: dict[str, dict] = {}
    counts: dict[str, int] = {}
    start, end = 2**63 - 1, 0
    for db in db3s:
        report.bytes_on_disk += db.stat().st_size
        try:
            conn = sqlite3.connect(db)  # read-write: a hot journal is rolled back on open
            try:
                rows = conn.execute(
                    "SELECT t.name, t.type, t.offered_qos_profiles, t.type_description_hash,"
                    " COUNT(m.id), MIN(m.timestamp), MAX(m.timestamp)"
                    " FROM topics t LEFT JOIN messages m ON m.topic_id = t.id GROUP BY t.id ORDER BY t.id"
                ).fetchall()
            finally:
                conn.close()
        except sqlite3.Error as exc:
            raise BagError(f"bag file {db}: cannot read it as a rosbag2 sqlite3 file: {exc}") from exc
        for name, msgtype, qos, digest, n, lo, hi in rows:
            topics.setdefault(
                name,
                {
                    "name": name,
                    "type": msgtype,
                    "offered_qos_profiles": parse_qos(qos or ""),
                    "type_description_hash": digest or "",
                },
            )
            counts[name] = counts.get(name, 0) + n
            if n:
                start, end = min(start, lo), max(end, hi)
    report.messages = dict(counts)
    report.start_ns, report.end_ns = (start, end) if sum(counts.values()) else (0, 0)
    if not report.already_complete:
        metadata = bag_metadata(
            "sqlite3",
            [d.name for d in db3s],
            list(topics.values()),
            [counts[t] for t in topics],
            report.start_ns,
            report.end_ns,
        )
        write_metadata_yaml(bag_dir, metadata)
    return report
