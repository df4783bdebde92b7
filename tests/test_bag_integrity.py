"""`ship-sim recover` and `ship-sim analyze` on damaged or partial bags of a real run (issue 21).

One real 3 s run (`ship-sim run`, a subprocess) makes the bag; each test copies it, damages
the copy (a flipped byte in a chunk, a torn tail, a garbage metadata.yaml, a topic left
out) and runs the CLI on it in a subprocess.  What survives is counted chunk by chunk on
the original with the mcap reader.
"""

from __future__ import annotations

import io
import os
import shutil
import struct
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import Chunk, Message
from mcap.stream_reader import StreamReader, breakup_chunk
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

VENV_BIN = Path(sys.executable).parent
ENV = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}


def ship_sim(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(VENV_BIN / "ship-sim"), *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=ENV,
        stdin=subprocess.DEVNULL,
    )


@pytest.fixture(scope="module")
def real_bag(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("run") / "run"
    done = ship_sim(
        "run",
        "paper_uncertain_compensated",
        "--duration",
        "3",
        "--no-analyze",
        "--out",
        str(out),
        timeout=180,
    )
    assert done.returncode == 0, done.stderr
    return out / "bag"


def chunks_of(mcap_file: Path) -> list[dict]:
    """Each chunk of the file in order: its offset, length and messages per topic (mcap reader)."""
    with open(mcap_file, "rb") as f:
        summary = make_reader(f).get_summary()
        topics = {cid: c.topic for cid, c in summary.channels.items()}
        out = []
        for index in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
            f.seek(index.chunk_start_offset)
            raw = f.read(index.chunk_length)
            chunk = next(StreamReader(io.BytesIO(raw), skip_magic=True, emit_chunks=True).records)
            assert isinstance(chunk, Chunk)
            records = breakup_chunk(chunk, validate_crc=True)
            counts = Counter(topics[r.channel_id] for r in records if isinstance(r, Message))
            out.append(
                {
                    "offset": index.chunk_start_offset,
                    "length": index.chunk_length,
                    "messages": counts,
                    "message_records": _message_records(index.chunk_start_offset, chunk),
                }
            )
    return out


def _message_records(offset: int, chunk: Chunk) -> tuple[int, int]:
    """Where in the file the chunk's message records are (from its first message record to its
    end): the schema and channel records come first, in the first chunk (as rosbag2 writes them)."""
    # opcode, length; start, end time; uncompressed size and crc; compression; records length
    records_at = offset + 1 + 8 + 8 + 8 + 8 + 4 + 4 + len(chunk.compression) + 8
    position = 0
    while chunk.data[position] != Opcode.MESSAGE:
        (length,) = struct.unpack_from("<Q", chunk.data, position + 1)
        position += 1 + 8 + length
    return records_at + position, records_at + len(chunk.data)


def copy_bag(real_bag: Path, tmp_path: Path) -> tuple[Path, Path]:
    bag = tmp_path / "bag"
    shutil.copytree(real_bag, bag)
    return bag, bag / "bag_0.mcap"


def flip(path: Path, offset: int) -> None:
    with open(path, "r+b") as f:
        f.seek(offset)
        byte = f.read(1)
        f.seek(offset)
        f.write(bytes([byte[0] ^ 0xFF]))


def bag_counts(bag: Path) -> Counter:
    """topic -> messages, read by rosbags decoding every message (as `analyze` reads a bag)."""
    counts: Counter = Counter()
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for connection, _, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            counts[connection.topic] += 1
    return counts


def expected_without(chunks: list[dict], lost: int) -> Counter:
    kept: Counter = Counter()
    for i, chunk in enumerate(chunks):
        if i != lost:
            kept.update(chunk["messages"])
    return kept


# ---- issue 21, items 1 and 2: recover skips a corrupt chunk, and never calls a corrupt bag complete


@pytest.mark.parametrize(
    ("lost", "where", "finished"),
    [
        (1, "records", True),  # a complete bag (summary, footer, metadata.yaml), its second chunk
        (0, "records", True),  # its first chunk, which holds every schema and channel record
        (1, "records", False),  # a bag torn after its last chunk, no metadata.yaml (a killed recorder)
        # its first chunk: no summary to take the channels from; they are read from the corrupt chunk
        (0, "records", False),
        (1, "length", False),  # the chunk's own length field: reading resynchronises on the next chunk
    ],
)
def test_recover_skips_a_corrupt_chunk_and_keeps_every_intact_one(real_bag, tmp_path, lost, where, finished):
    bag, mcap_file = copy_bag(real_bag, tmp_path)
    chunks = chunks_of(mcap_file)
    assert len(chunks) >= 3, chunks
    if not finished:  # cut after the last chunk and its message index: no summary, no footer
        data_end = max(c["offset"] + c["length"] for c in chunks)
        with open(mcap_file, "r+b") as f:
            f.truncate(data_end + 600)  # some message index records of the last chunk stay
        (bag / "metadata.yaml").unlink()
    chunk = chunks[lost]
    # a byte in the middle of the chunk's message records, or the high byte of its record length
    first, end = chunk["message_records"]
    flip(mcap_file, (first + end) // 2 if where == "records" else chunk["offset"] + 8)
    done = ship_sim("recover", str(bag))
    assert done.returncode == 0, done.stderr
    assert "already complete" not in done.stdout and "Traceback" not in done.stderr, done.stdout
    assert "skipped 1 corrupt chunk" in done.stdout, done.stdout
    assert f"{sum(chunk['messages'].values())} messages" in done.stdout, done.stdout
    assert bag_counts(bag) == expected_without(chunks, lost)
    assert not list(bag.glob("*.unfinished"))


def test_a_chunk_with_a_bad_crc_is_not_complete_and_analyze_reads_the_rebuilt_bag(real_bag, tmp_path):
    bag, mcap_file = copy_bag(real_bag, tmp_path)
    chunks = chunks_of(mcap_file)
    flip(mcap_file, chunks[2]["offset"] + 1000)
    done = ship_sim("recover", str(bag))
    assert done.returncode == 0 and "already complete" not in done.stdout, done.stdout + done.stderr
    analyzed = ship_sim("analyze", str(bag), "--out", str(tmp_path / "analysis"))
    assert analyzed.returncode == 0, analyzed.stderr
    assert bag_counts(bag) == expected_without(chunks, 2)


@pytest.mark.parametrize(
    "garbage",
    [
        "rosbag2_bagfile_information: [unclosed\n",  # not YAML
        "just a string\n",  # YAML, not a rosbag2 metadata
        None,  # rosbag2 metadata of another file (its message count is off)
    ],
)
def test_a_garbage_metadata_yaml_is_rebuilt_not_called_complete(real_bag, tmp_path, garbage):
    bag, mcap_file = copy_bag(real_bag, tmp_path)
    original = bag_counts(real_bag)
    metadata = bag / "metadata.yaml"
    if garbage is None:
        garbage = metadata.read_text().replace(f"message_count: {sum(original.values())}", "message_count: 7")
    metadata.write_text(garbage)
    done = ship_sim("recover", str(bag))
    assert done.returncode == 0 and "already complete" not in done.stdout, done.stdout + done.stderr
    assert "metadata.yaml" in done.stdout, done.stdout  # the user is told why it was rebuilt
    assert bag_counts(bag) == original  # every message kept
    again = ship_sim("recover", str(bag))  # now it is complete
    assert again.returncode == 0 and "already complete" in again.stdout, again.stdout


def test_an_intact_bag_is_still_complete(real_bag, tmp_path):
    bag, mcap_file = copy_bag(real_bag, tmp_path)
    before = mcap_file.read_bytes()
    done = ship_sim("recover", str(bag))
    assert done.returncode == 0 and "already complete" in done.stdout, done.stdout + done.stderr
    assert mcap_file.read_bytes() == before


# ---- issue 21, item 3: analyze of a bag without an optional topic


def copy_without(source: Path, target: Path, drop: set[str]) -> None:
    """The bag's messages minus the topics in drop, written with rosbags' writer (version 9, MCAP)."""
    typestore = get_typestore(Stores.ROS2_JAZZY)
    with (
        AnyReader([source], default_typestore=typestore) as reader,
        Writer(target, version=9, storage_plugin=StoragePlugin.MCAP) as writer,
    ):
        connections = {
            c.id: writer.add_connection(c.topic, c.msgtype, typestore=typestore)
            for c in reader.connections
            if c.topic not in drop
        }
        kept = [c for c in reader.connections if c.id in connections]
        for connection, t, raw in reader.messages(connections=kept):
            writer.write(connections[connection.id], t, raw)


OPTIONAL = [
    "/diagnostics",
    "/ship/control/wrench",
    "/ship/control/analysis",
    "/ship/disturbance/wrench",
    "/ship/disturbance/analysis",
]


@pytest.mark.parametrize("drop", [*OPTIONAL, "all of them"])
def test_analyze_a_bag_without_an_optional_topic(real_bag, tmp_path, drop):
    dropped = set(OPTIONAL) if drop == "all of them" else {drop}
    bag = tmp_path / "bag"
    copy_without(real_bag, bag, dropped)
    done = ship_sim("analyze", str(bag), "--out", str(tmp_path / "analysis"))
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
    assert (tmp_path / "analysis" / "metrics.json").exists()


def test_analyze_a_bag_without_odometry_is_one_line(real_bag, tmp_path):
    bag = tmp_path / "bag"
    with AnyReader([real_bag]) as reader:
        every = {c.topic for c in reader.connections}
    copy_without(real_bag, bag, every - {"/clock"})  # nothing analyze reads is left
    done = ship_sim("analyze", str(bag), "--out", str(tmp_path / "analysis"))
    assert done.returncode == 2, done.stderr
    line = f"ship-sim analyze: cannot read bag {bag}: bag {bag}: no odometry recorded"
    assert done.stderr.strip().splitlines() == [line]
