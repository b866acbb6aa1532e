"""
rosbag2 bags in MCAP storage: write, read back, recover.

A bag is a directory holding ``metadata.yaml`` (rosbag2 metadata version 9) and one
``<name>.mcap`` file (storage ``mcap``, profile ``ros2``, ros2msg schemas, ``cdr`` messages,
each channel carrying the publishers' offered QoS), which is what ``ros2 bag info`` and
``ros2 bag play`` of a Jazzy install read. Writing and reading go through rosbags with its
Jazzy type store; recovery of a bag whose writer was killed reads the MCAP with ``mcap``'s
stream reader, which needs no footer.

As Jazzy's rosbag2 writes them, the bag says ``ros_distro: jazzy`` (rosbags says
``rosbags``), and each MCAP channel carries its type's RIHS01 hash as ``topic_type_hash``
beside ``offered_qos_profiles`` (rosbags writes the hash only to metadata.yaml).

rosbags writes every chunk with a CRC of 0 (MCAP's "not computed"); :class:`BagWriter`
fills in the CRC-32 of each chunk's records as the chunk is written, and reading checks it:
a damaged chunk is an error (:class:`BagError`), never data. Bags without CRCs (written
elsewhere) are read unchecked.

rosbags keeps the MCAP chunk being written in memory until it reaches 1 MiB, so a killed
writer would lose it. :meth:`BagWriter.flush` closes that chunk and hands it to the
operating system; a recorder calls it periodically, and a SIGKILL then loses at most what
arrived since the last flush.
"""

from dataclasses import dataclass
from io import BytesIO
from pathlib import Path
import struct
from typing import Dict, Iterator, Mapping, Optional, Sequence, Tuple, Union
import zlib

from mcap.exceptions import McapError
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from rosbags.interfaces import Qos
from rosbags.rosbag2 import Reader, ReaderError, StoragePlugin, Writer, WriterError
from rosbags.rosbag2 import storage_mcap
from rosbags.rosbag2.metadata import parse_qos
from rosbags.serde import SerdeError
from rosbags.typesys import get_typestore, Stores
import yaml

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
ROS_DISTRO = 'jazzy'
METADATA_FILE = 'metadata.yaml'
# a Chunk record: opcode (1), length (8), message start, end and uncompressed size (8 each),
# then the uncompressed CRC-32 (4)
CHUNK_CRC_OFFSET = 1 + 8 + 3 * 8
# what a damaged file makes the readers raise, besides their own errors
DAMAGE = (OSError, EOFError, struct.error, ValueError, KeyError, IndexError, TypeError,
          AttributeError, UnicodeDecodeError, zlib.error)

PathLike = Union[str, Path]


class BagError(Exception):
    """A bag that cannot be written, read or recovered; the message says why and what to do."""


def known_type(msgtype: str) -> bool:
    """Return whether a message type (``pkg/msg/Name``) can be written and read back."""
    return msgtype in TYPESTORE.fielddefs


class BagWriter:
    """
    Writes one rosbag2 MCAP bag from already serialized messages (no re-encoding).

    Use as a context manager, or call :meth:`close`; a bag that is not closed has no
    ``metadata.yaml`` and no MCAP footer (see :func:`recover_bag`).
    """

    def __init__(self, path: PathLike, *, custom_data: Optional[Mapping[str, str]] = None):
        """
        Create the bag directory ``path``, which must not exist yet.

        :param custom_data: strings kept in metadata.yaml's ``custom_data``
        :raises BagError: if ``path`` exists or cannot be created
        """
        self.path = Path(path).expanduser()
        if self.path.exists():
            msg = f'bag {str(self.path)!r} exists already; choose another name or remove it'
            raise BagError(msg)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
            for key, value in (custom_data or {}).items():
                self._writer.set_custom_data(key, value)
            self._writer.open()
        except (OSError, WriterError) as error:
            msg = f'bag {str(self.path)!r} cannot be created: {error}'
            raise BagError(msg) from None
        storage = self._writer.storage
        needed = ('close_chunk', 'chunk', 'channels', 'channel_stats', 'schemas')
        if not all(hasattr(storage, name) for name in needed):
            msg = 'this rosbags version has no MCAP chunk control; install the pinned one'
            raise BagError(msg)
        self._close_chunk_without_crc = storage.close_chunk
        storage.close_chunk = self._close_chunk
        storage.add_connection = self._add_channel
        self._connections: Dict[str, object] = {}
        self.counts: Dict[str, int] = {}
        self.closed = False

    def add_topic(self, topic: str, msgtype: str, offered_qos: Sequence[Qos] = ()) -> None:
        """
        Add a topic before writing its first message.

        :param msgtype: ``pkg/msg/Name``; its ros2msg schema and type hash come from the
            Jazzy type store
        :raises BagError: if the type is unknown to the type store
        """
        if not known_type(msgtype):
            msg = f'topic {topic!r}: message type {msgtype!r} is not in the Jazzy type store'
            raise BagError(msg)
        self._connections[topic] = self._writer.add_connection(
            topic, msgtype, typestore=TYPESTORE, offered_qos_profiles=list(offered_qos))
        self.counts[topic] = 0

    def set_custom_data(self, key: str, value: str) -> None:
        """Set one string of metadata.yaml's ``custom_data`` (written at :meth:`close`)."""
        self._writer.set_custom_data(key, value)

    def has_topic(self, topic: str) -> bool:
        """Return whether ``topic`` was added."""
        return topic in self._connections

    def write(self, topic: str, log_time_ns: int, data: bytes) -> None:
        """Write one serialized message received at ``log_time_ns`` [ns]."""
        self._writer.write(self._connections[topic], int(log_time_ns), data)
        self.counts[topic] += 1

    def _add_channel(self, connection, offered_qos_profiles: str) -> None:
        """Write a channel as rosbags does, with the topic_type_hash that rosbag2 adds."""
        storage = self._writer.storage
        metadata = BytesIO()
        for text in ('offered_qos_profiles', offered_qos_profiles,
                     'topic_type_hash', connection.digest):
            storage_mcap.write_string(metadata, text)
        storage.channels.append(storage_mcap.Channel(
            connection.id, connection.msgtype, connection.topic,
            connection.ext.serialization_format, metadata.getvalue()))
        storage.channel_stats[connection.id] = 0
        storage_mcap.write_channel(storage.chunk.bio, storage.channels[-1], storage.schemas)

    def _close_chunk(self) -> None:
        """Write the pending chunk as rosbags does, then its CRC in place of rosbags' 0."""
        storage = self._writer.storage
        crc = zlib.crc32(storage.chunk.bio.getbuffer())
        start = storage.bio.tell()
        self._close_chunk_without_crc()
        end = storage.bio.tell()
        storage.bio.seek(start + CHUNK_CRC_OFFSET)
        storage.bio.write(struct.pack('<I', crc))
        storage.bio.seek(end)

    def flush(self) -> None:
        """Complete the pending MCAP chunk and pass it to the operating system."""
        if self.closed:
            return
        storage = self._writer.storage
        if storage.chunk.bio.tell():
            storage.close_chunk()
        storage.bio.flush()

    def close(self) -> None:
        """Finish the bag: MCAP summary and footer, then metadata.yaml."""
        if not self.closed:
            self.closed = True
            self._writer.close()
            # rosbags names itself as the distribution; rosbag2 names the ROS distribution
            metadata = self.path / METADATA_FILE
            text = metadata.read_text(encoding='utf-8')
            metadata.write_text(text.replace('  ros_distro: rosbags\n',
                                             f'  ros_distro: {ROS_DISTRO}\n', 1),
                                encoding='utf-8')

    def __enter__(self) -> 'BagWriter':
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# --- reading ----------------------------------------------------------------------------

@dataclass(frozen=True)
class BagTopic:
    """One recorded topic, as metadata.yaml lists it."""

    name: str
    msgtype: str
    count: int
    offered_qos: Tuple[Qos, ...]


@dataclass(frozen=True)
class BagInfo:
    """What a closed bag holds."""

    path: Path
    topics: Dict[str, BagTopic]
    custom_data: Dict[str, str]
    start_ns: int          # [ns] first log time
    duration_ns: int       # [ns]
    message_count: int


def _bag_directory(path: PathLike) -> Path:
    path = Path(path).expanduser()
    if path.is_file() and path.suffix == '.mcap':
        path = path.parent
    if not path.is_dir():
        msg = f'bag {str(path)!r}: no such directory'
        raise BagError(msg)
    if not (path / METADATA_FILE).is_file():
        msg = (f'bag {str(path)!r} has no {METADATA_FILE}: it was not closed (recorder '
               f'killed?); `ddt recover {path}` rebuilds it from the MCAP file')
        raise BagError(msg)
    return path


def bag_info(path: PathLike) -> BagInfo:
    """
    Return the topics, counts and custom data of a closed bag.

    :raises BagError: if ``path`` is not a readable, closed rosbag2 bag
    """
    path = _bag_directory(path)
    try:
        with (path / METADATA_FILE).open(encoding='utf-8') as stream:
            metadata = yaml.safe_load(stream)['rosbag2_bagfile_information']
        custom = metadata.get('custom_data') or {}
        with Reader(path) as reader:
            topics = {}
            for name, info in reader.topics.items():
                connection = info.connections[0]
                topics[name] = BagTopic(name, info.msgtype or '', info.msgcount,
                                        tuple(connection.ext.offered_qos_profiles))
        return BagInfo(path, topics, {str(k): str(v) for k, v in custom.items()},
                       int(metadata['starting_time']['nanoseconds_since_epoch']),
                       int(metadata['duration']['nanoseconds']),
                       int(metadata['message_count']))
    except (ReaderError, yaml.YAMLError, *DAMAGE) as error:
        msg = f'bag {str(path)!r} cannot be read: {error}'
        raise BagError(msg) from None


def read_messages(path: PathLike, topics: Optional[Sequence[str]] = None
                  ) -> Iterator[Tuple[str, str, int, bytes]]:
    """
    Yield (topic, msgtype, log time [ns], serialized bytes) of a closed bag, by log time.

    :param topics: only these topics; None for all
    :raises BagError: if the bag cannot be read
    """
    path = _bag_directory(path)
    try:
        with Reader(path) as reader:
            connections = [c for c in reader.connections
                           if topics is None or c.topic in topics]
            for connection, timestamp, data in reader.messages(connections=connections):
                yield connection.topic, connection.msgtype, timestamp, data
    except (ReaderError, *DAMAGE) as error:
        msg = f'bag {str(path)!r} is damaged or unreadable: {error or type(error).__name__}'
        raise BagError(msg) from None


def verify_bag(path: PathLike) -> int:
    """
    Read every message of a closed bag, checking each chunk's CRC; return the message count.

    :raises BagError: if any part of the bag cannot be read or fails its checksum
    """
    return sum(1 for _ in read_messages(path))


def type_name(message_class) -> str:
    """Return ``pkg/msg/Name`` of an rclpy message class (nav_msgs.msg.Odometry and the like)."""
    return f'{message_class.__module__.split(".")[0]}/msg/{message_class.__name__}'


def deserialize(data: bytes, msgtype: str, topic: str = ''):
    """
    Return a serialized message as a rosbags message object (attribute access).

    The nodes decode their high-rate inputs with it too (raw subscriptions): for a
    nav_msgs/Odometry it takes about 9 us here, rclpy's own message object about 60 us.

    :raises BagError: naming the topic, if the bytes are no message of that type
    """
    try:
        return TYPESTORE.deserialize_cdr(data, msgtype)
    except (SerdeError, *DAMAGE) as error:
        where = f'topic {topic!r}: ' if topic else ''
        msg = f'{where}a message cannot be decoded as {msgtype}: {error or type(error).__name__}'
        raise BagError(msg) from None


# --- recovery ---------------------------------------------------------------------------

@dataclass(frozen=True)
class Recovery:
    """The outcome of :func:`recover_bag`."""

    output: Path
    counts: Dict[str, int]     # messages recovered per topic
    complete: bool             # the source MCAP had its footer (nothing was cut off)
    skipped: Tuple[str, ...]   # topics whose type the type store does not know

    @property
    def messages(self) -> int:
        """Return the number of recovered messages."""
        return sum(self.counts.values())

    def describe(self) -> str:
        """Return what was recovered, as ``ddt recover`` prints it."""
        lines = [f'recovered {self.messages} messages on {len(self.counts)} topics into '
                 f'{self.output}' + ('' if self.complete else ' (the source is cut off or '
                                     'damaged; what follows its last good record is lost)')]
        lines += [f'  {topic:<24}{count:>8}' for topic, count in self.counts.items()]
        if self.skipped:
            lines.append('not recovered (type unknown): ' + ', '.join(self.skipped))
        return '\n'.join(lines)


def recover_bag(path: PathLike, output: Optional[PathLike] = None) -> Recovery:
    """
    Rebuild a complete bag from the MCAP file of a bag whose writer never closed it.

    Reads the file record by record up to where it was cut off and writes every complete
    message, with its topic, type, offered QoS and log time, into a new bag.

    :param path: the unfinished bag directory (or its .mcap file)
    :param output: the new bag directory; default ``<path>_recovered``
    :raises BagError: if there is no MCAP file to read or the output exists
    """
    path = Path(path).expanduser()
    files = [path] if path.suffix == '.mcap' else sorted(path.glob('*.mcap'))
    if len(files) != 1 or not files[0].is_file():
        msg = f'bag {str(path)!r}: expected one .mcap file to recover, found {len(files)}'
        raise BagError(msg)
    source = files[0]
    directory = source.parent
    output = Path(output) if output is not None else \
        directory.with_name(directory.name + '_recovered')
    schemas: Dict[int, Schema] = {}
    topics: Dict[int, str] = {}
    skipped = []
    complete = False
    with source.open('rb') as stream, BagWriter(output) as writer:
        records = StreamReader(stream, validate_crcs=True).records
        try:
            for record in records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    _recover_channel(writer, record, schemas, topics, skipped)
                elif isinstance(record, Message) and record.channel_id in topics:
                    writer.write(topics[record.channel_id], record.log_time, record.data)
            complete = True
        except (McapError, *DAMAGE):
            pass   # the file ends (or is damaged) here: keep what came before
        return Recovery(output, dict(writer.counts), complete, tuple(skipped))


def _recover_channel(writer: BagWriter, channel: Channel, schemas: Dict[int, Schema],
                     topics: Dict[int, str], skipped: list) -> None:
    schema = schemas.get(channel.schema_id)
    msgtype = schema.name if schema is not None else ''
    if not known_type(msgtype):
        skipped.append(channel.topic)
        return
    offered = parse_qos(channel.metadata.get('offered_qos_profiles', ''))
    if not writer.has_topic(channel.topic):
        writer.add_topic(channel.topic, msgtype, offered)
    topics[channel.id] = channel.topic
