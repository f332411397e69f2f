"""rosbag2 MCAP bags of crane runs: write (with periodic flush), read, recover (no rclpy).

Writing: :class:`BagWriter` wraps rosbags' rosbag2 writer (version 8, MCAP storage) with the
crane_interfaces definitions registered from their ``.msg`` text, so every message type's
definition is embedded in the file (Foxglove and the mcap tools decode it without our
packages). Log times are the messages' own stamps (simulated time), so a lockstep run's bag
is the same every time.

Surviving a kill: rosbags keeps the open chunk in memory and writes the summary and
metadata.yaml on close. :meth:`BagWriter.flush` closes the pending chunk and flushes it to the
file; the recorder calls it every ``flush_interval`` seconds. A recorder killed with SIGKILL
therefore leaves a complete MCAP prefix (header, schema and channel records, whole chunks)
without summary, footer or metadata.yaml; :func:`read_messages` reads such a file by
streaming its records and stopping cleanly at the first incomplete one, and
:func:`recover` writes a clean bag from it.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

INTERFACES = "crane_interfaces"

# Topic (relative to the crane's namespace unless absolute) -> message type.
CRANE_TOPICS: dict[str, str] = {
    "joystick": f"{INTERFACES}/msg/JoystickCommand",
    "trolley_state": f"{INTERFACES}/msg/TrolleyState",
    "sway_angle": f"{INTERFACES}/msg/SwayAngle",
    "sway_angle_true": f"{INTERFACES}/msg/SwayAngle",
    "sway_angle_estimate": f"{INTERFACES}/msg/SwayAngle",
    "drive_force": f"{INTERFACES}/msg/DriveForce",
    "shaper/velocity_reference": f"{INTERFACES}/msg/VelocityReference",
    "trajectory/velocity_reference": f"{INTERFACES}/msg/VelocityReference",
    "markers": "visualization_msgs/msg/MarkerArray",
    "/clock": "rosgraph_msgs/msg/Clock",
    "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
}


class BagError(Exception):
    """A bag that cannot be read; the message names the file and what is wrong."""


def full_topic(namespace: str, topic: str) -> str:
    return topic if topic.startswith("/") else f"{namespace.rstrip('/')}/{topic}"


def crane_topics(namespace: str = "/crane") -> dict[str, str]:
    return {full_topic(namespace, t): kind for t, kind in CRANE_TOPICS.items()}


def _msg_dir() -> Path:
    """Installed .msg files of crane_interfaces (<prefix>/share/crane_interfaces/msg)."""
    return Path(sys.prefix) / "share" / INTERFACES / "msg"


def typestore() -> Typestore:
    """ROS 2 Jazzy's types plus crane_interfaces, registered from the installed .msg text."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for path in sorted(_msg_dir().glob("*.msg")):
        types.update(get_types_from_msg(path.read_text(), f"{INTERFACES}/msg/{path.stem}"))
    if not types:
        raise BagError(f"no crane_interfaces message definitions found in {_msg_dir()}")
    store.register(types)
    return store


class BagWriter:
    """A rosbag2 (MCAP) bag being written; topics are added on first use."""

    def __init__(self, path: Path, store: Typestore | None = None) -> None:
        self.path = Path(path)
        self.store = store or typestore()
        self._writer = Writer(self.path, version=8, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._connections: dict[str, Any] = {}
        self.counts: dict[str, int] = {}

    def write_raw(
        self, topic: str, msgtype: str, log_time_ns: int, cdr: bytes | memoryview
    ) -> None:
        conn = self._connections.get(topic)
        if conn is None:
            conn = self._writer.add_connection(topic, msgtype, typestore=self.store)
            self._connections[topic] = conn
        self._writer.write(conn, log_time_ns, cdr)
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def write(self, topic: str, msgtype: str, log_time_ns: int, msg: Any) -> None:
        """Write a rosbags message object (as the offline runner makes them)."""
        self.write_raw(topic, msgtype, log_time_ns, self.store.serialize_cdr(msg, msgtype))

    def flush(self) -> None:
        """Put everything written so far into the file as whole MCAP chunks."""
        storage: Any = self._writer.storage  # rosbags' MCAP writer, beyond its protocol
        if storage is not None and storage.chunk.bio.tell():
            storage.close_chunk()
            storage.bio.flush()

    def set_metadata(self, key: str, value: str) -> None:
        """A string stored in metadata.yaml's custom_data (written when the bag closes)."""
        self._writer.set_custom_data(key, value)

    def close(self) -> None:
        if self._writer.storage is not None:
            self._writer.close()


@dataclass(frozen=True)
class BagMessage:
    topic: str
    msgtype: str
    log_time_ns: int
    msg: Any  # deserialized rosbags message (or the CDR bytes, read with raw=True)


def _mcap_file(path: Path) -> Path:
    path = Path(path)
    if path.is_file() and path.suffix == ".mcap":
        return path
    if path.is_file():
        raise BagError(f"{path}: not a bag: a bag is a directory (or its .mcap file)")
    if not path.is_dir():
        raise BagError(f"{path}: no such bag directory")
    files = sorted(path.glob("*.mcap"))
    if not files:
        raise BagError(f"{path}: not a bag: no .mcap file in it")
    return files[0]


def is_closed(path: Path) -> bool:
    """Whether the bag was closed cleanly (metadata.yaml written)."""
    return (Path(path) / "metadata.yaml").is_file() if Path(path).is_dir() else True


def read_messages(
    path: Path, store: Typestore | None = None, raw: bool = False
) -> Iterator[BagMessage]:
    """Every message of a bag in file order, also from a truncated (killed) recording.

    Streams the MCAP records; a file cut off mid-record ends the iteration at the last
    complete message. A file that is not MCAP at all, or whose records are corrupt, raises
    BagError naming the file and the problem. With ``raw`` the messages stay CDR bytes.
    """
    from mcap.exceptions import EndOfFile, McapError
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader

    store = store or typestore()
    mcap_path = _mcap_file(path)
    channels: dict[int, tuple[str, str]] = {}
    schemas: dict[int, str] = {}
    size = mcap_path.stat().st_size
    with mcap_path.open("rb") as stream:
        reader = StreamReader(stream, skip_magic=False)
        try:
            for record in reader.records:
                if isinstance(record, Schema):
                    schemas[record.id] = record.name
                elif isinstance(record, Channel):
                    channels[record.id] = (record.topic, schemas.get(record.schema_id, ""))
                elif isinstance(record, Message):
                    if record.channel_id not in channels:
                        raise BagError(
                            f"{mcap_path}: message on unknown channel {record.channel_id}"
                        )
                    topic, msgtype = channels[record.channel_id]
                    if raw:
                        yield BagMessage(topic, msgtype, record.log_time, bytes(record.data))
                        continue
                    try:
                        msg = store.deserialize_cdr(record.data, msgtype)
                    except Exception as exc:  # rosbags raises several kinds on bad CDR
                        raise BagError(
                            f"{mcap_path}: corrupt {msgtype} message on {topic} "
                            f"at {record.log_time} ns: {exc}"
                        ) from None
                    yield BagMessage(topic, msgtype, record.log_time, msg)
        except BagError:
            raise
        except Exception as exc:  # mcap raises many kinds on damage (struct, value, ...)
            # A record cut off by the end of the file is a recording that was killed (or a
            # copy cut short): everything before the cut has been read. Damage anywhere
            # else is corruption.
            if isinstance(exc, EndOfFile) or stream.tell() >= size:
                return
            kind = "not a readable MCAP file" if isinstance(exc, McapError) else "corrupt"
            raise BagError(
                f"{mcap_path}: {kind} at byte {stream.tell()}: {type(exc).__name__}: {exc}"
            ) from None


@dataclass(frozen=True)
class TopicInfo:
    msgtype: str
    count: int
    first_ns: int
    last_ns: int


def custom_data(path: Path) -> dict[str, str]:
    """metadata.yaml's custom_data of a cleanly closed bag ({} otherwise)."""
    import yaml

    meta = Path(path) / "metadata.yaml"
    if not meta.is_file():
        return {}
    try:
        doc = yaml.safe_load(meta.read_text())
    except yaml.YAMLError as exc:
        raise BagError(f"{meta}: not valid YAML: {exc}") from None
    info = (doc or {}).get("rosbag2_bagfile_information", {})
    return dict(info.get("custom_data") or {})


def info(path: Path) -> dict[str, Any]:
    topics: dict[str, TopicInfo] = {}
    for m in read_messages(path):
        t = topics.get(m.topic)
        topics[m.topic] = TopicInfo(
            m.msgtype,
            (t.count if t else 0) + 1,
            min(t.first_ns, m.log_time_ns) if t else m.log_time_ns,
            max(t.last_ns, m.log_time_ns) if t else m.log_time_ns,
        )
    if not topics:
        raise BagError(
            f"{_mcap_file(path)}: no complete message in it (empty, or truncated "
            "before the first flush)"
        )
    first = min((t.first_ns for t in topics.values()), default=0)
    last = max((t.last_ns for t in topics.values()), default=0)
    return {
        "path": str(path),
        "closed_cleanly": is_closed(path),
        "duration_s": (last - first) / 1e9 if topics else 0.0,
        "start_s": first / 1e9,
        "messages": sum(t.count for t in topics.values()),
        "topics": {k: vars(v) for k, v in sorted(topics.items())},
    }


def recover(path: Path, out: Path) -> int:
    """Write the readable messages of ``path`` (e.g. a killed recording) as a clean bag."""
    store = typestore()
    writer = BagWriter(out, store)
    n = 0
    try:
        for m in read_messages(path, store):
            writer.write(m.topic, m.msgtype, m.log_time_ns, m.msg)
            n += 1
    finally:
        writer.close()
    return n
