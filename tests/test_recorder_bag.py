"""The chunked MCAP writer and recover_bag, without ROS: real files, read by rosbags and mcap."""

from __future__ import annotations

import shutil

import pytest
import yaml
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from ship_recorder.bag_recovery import BagError, ChunkedMcapBag, recover_bag

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
INFINITE = QosTime(9223372036, 854775807)
OFFER = Qos(
    QosHistory.UNKNOWN,
    0,
    QosReliability.RELIABLE,
    QosDurability.TRANSIENT_LOCAL,
    INFINITE,
    INFINITE,
    QosLiveliness.AUTOMATIC,
    INFINITE,
    False,
)


def wrench(t_ns: int) -> bytes:
    msgtype = TYPESTORE.types["geometry_msgs/msg/WrenchStamped"]
    header = TYPESTORE.types["std_msgs/msg/Header"]
    time_ = TYPESTORE.types["builtin_interfaces/msg/Time"]
    vector = TYPESTORE.types["geometry_msgs/msg/Vector3"]
    wrench_ = TYPESTORE.types["geometry_msgs/msg/Wrench"]
    msg = msgtype(
        header(time_(t_ns // 10**9, t_ns % 10**9), "base_link_frd"),
        wrench_(vector(float(t_ns), 0.0, 0.0), vector(0.0, 0.0, 0.0)),
    )
    return bytes(TYPESTORE.serialize_cdr(msg, "geometry_msgs/msg/WrenchStamped"))


def write_bag(path, n=2000, step_ns=10_000_000, close=True, **bounds):
    bag = ChunkedMcapBag(path, TYPESTORE, **bounds)
    a = bag.add_connection("/ship/control/wrench", "geometry_msgs/msg/WrenchStamped", [OFFER])
    b = bag.add_connection("/ship/disturbance/wrench", "geometry_msgs/msg/WrenchStamped", [OFFER, OFFER])
    for k in range(n):
        bag.write(a, k * step_ns, wrench(k * step_ns))
        bag.write(b, k * step_ns, wrench(k * step_ns))
    if close:
        bag.close()
    return bag


def read_all(bag):
    with AnyReader([bag]) as reader:
        out = [
            (c.topic, t, reader.deserialize(raw, c.msgtype).wrench.force.x) for c, t, raw in reader.messages()
        ]
    with Reader(bag) as reader:
        assert sum(1 for _ in reader.messages()) == len(out)
    files = list(bag.glob("*.mcap"))
    assert len(files) == 1
    with open(files[0], "rb") as f:
        reader = make_reader(f)
        assert reader.get_header().profile == "ros2"
        mcap_messages = list(reader.iter_messages())
        assert len(mcap_messages) == len(out)
        for schema, channel, _ in mcap_messages[:1]:
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            assert b"MSG: std_msgs/Header" in schema.data
            assert "reliability: reliable" in channel.metadata["offered_qos_profiles"]
        # as rosbag2 Jazzy's MCAP storage writes them: each channel's type hash, and the
        # distribution beside the serialized metadata (a closed bag and a recovered one alike)
        for channel in reader.get_summary().channels.values():
            schema = reader.get_summary().schemas[channel.schema_id]
            assert channel.metadata["topic_type_hash"] == TYPESTORE.hash_rihs01(schema.name)
            assert channel.metadata["topic_type_hash"].startswith("RIHS01_")
        records = {m.name: m.metadata for m in reader.iter_metadata()}
        assert records["rosbag2"]["ROS_DISTRO"] == "jazzy" and "serialized_metadata" in records["rosbag2"]
    return out


def test_a_closed_bag_reads_with_rosbags_and_mcap_in_rosbag2_layout(tmp_path):
    write_bag(tmp_path / "bag", n=500)
    out = read_all(tmp_path / "bag")
    assert len(out) == 1000
    meta = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    assert meta["relative_file_paths"] == ["bag_0.mcap"] and meta["message_count"] == 1000
    assert meta["duration"]["nanoseconds"] == 499 * 10_000_000
    topics = {t["topic_metadata"]["name"]: t for t in meta["topics_with_message_count"]}
    qos = topics["/ship/disturbance/wrench"]["topic_metadata"]["offered_qos_profiles"]
    assert (
        len(qos) == 2
        and qos[0]["durability"] == "transient_local"
        and qos[0]["deadline"]["sec"] == 9223372036
    )
    with Reader(tmp_path / "bag") as reader:
        connection = next(c for c in reader.connections if c.topic == "/ship/control/wrench")
        assert connection.ext.offered_qos_profiles == [OFFER]
        assert connection.digest.startswith("RIHS01_")


def test_chunks_are_on_disk_by_the_simulated_time_bound(tmp_path):
    bag = write_bag(tmp_path / "bag", n=1000, close=False)  # 10 s of bag time, 1 s per chunk
    assert bag.chunks_written >= 9
    on_disk = (tmp_path / "bag" / "bag_0.mcap").stat().st_size
    assert on_disk > 9 * 100 * 2 * 100  # about 9 s of 2 x 100 messages of ~100 bytes each


@pytest.mark.parametrize("cut", [0, 1, 7, 100, 5000, 20_000, -1])
def test_a_truncated_bag_is_recovered_up_to_its_last_complete_chunk(tmp_path, cut):
    bag = write_bag(tmp_path / "bag", n=1000, close=False)  # never closed: no summary, no metadata.yaml
    bag._file.flush()
    path = tmp_path / "bag" / "bag_0.mcap"
    full = path.read_bytes()
    assert not (tmp_path / "bag" / "metadata.yaml").exists()
    # cut the file inside its last complete chunk, at `cut` bytes from the end of the flushed data
    end = len(full) - (cut if cut >= 0 else len(full) // 2)
    path.write_bytes(full[:end])
    report = recover_bag(tmp_path / "bag")
    out = read_all(tmp_path / "bag")
    assert report.total == len(out) > 0
    assert report.bytes_on_disk == end and 0 <= report.bytes_dropped < 2 * 120 * 200 + 200
    assert not (tmp_path / "bag" / "bag_0.mcap.unfinished").exists()
    # what is recovered is a prefix of what was written, in time order, none invented
    stamps = sorted({t for _, t, _ in out})
    assert stamps == [k * 10_000_000 for k in range(len(stamps))]
    assert all(x == float(t) for _, t, x in out)
    if cut >= 0:
        assert len(stamps) >= 800  # at most the last 1 s chunk (and the torn one) is lost


def test_recovery_keeps_the_original_when_asked_and_says_what_it_did(tmp_path):
    write_bag(tmp_path / "bag", n=300, close=False)._file.flush()
    report = recover_bag(tmp_path / "bag", keep_original=True)
    assert (tmp_path / "bag" / "bag_0.mcap.unfinished").exists()
    text = report.summary()
    assert "recovered" in text and "/ship/control/wrench:" in text and "bytes dropped" in text
    again = recover_bag(tmp_path / "bag")
    assert again.already_complete and again.total == report.total


def test_nothing_to_recover_is_one_clear_error(tmp_path):
    with pytest.raises(BagError, match="no such bag folder"):
        recover_bag(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(BagError, match="no .mcap or .db3"):
        recover_bag(tmp_path / "empty")
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "junk_0.mcap").write_bytes(b"not an mcap at all")
    with pytest.raises(BagError, match="not an MCAP file"):
        recover_bag(tmp_path / "junk")
    # the original is kept aside, never lost
    assert (tmp_path / "junk" / "junk_0.mcap.unfinished").read_bytes() == b"not an mcap at all"


def test_a_write_error_names_the_bag_and_the_cause(tmp_path):
    bag = write_bag(tmp_path / "bag", n=200, close=False)
    bag._file.close()  # any later write fails like a full disk would: an OSError from the file
    bag._file = open("/dev/full", "wb")  # noqa: SIM115
    bag._mcap._Writer__stream = bag._file
    topic = bag.topics[0]
    with pytest.raises(BagError, match=r"bag .*bag_0\.mcap: cannot write: No space left on device"):
        for k in range(200, 2000):
            bag.write(topic, k * 10_000_000, wrench(k * 10_000_000))
    bag.close()
    assert not (tmp_path / "bag" / "metadata.yaml").exists()
    shutil.copy(tmp_path / "bag" / "bag_0.mcap", tmp_path / "copy.mcap")
    report = recover_bag(tmp_path / "bag")
    assert report.total >= 2 * 100  # the first second at least
