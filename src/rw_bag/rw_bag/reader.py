"""Read rosbag2 MCAP bags (ours, real rosbag2's, rosbags') without ROS.

:func:`open_bag` takes a bag directory (with or without ``metadata.yaml``) or a bare
``.mcap`` file, as ``ros2 bag info`` does. Messages come out raw (the CDR bytes) or decoded
from the bag's own schemas (mcap_ros2's parser; decoders compiled by rw_bag.cdr_compiled,
mcap_ros2's own decoder for what those do not cover), so no interface package is needed. A file
without a readable summary (a killed recorder, a cut copy) is scanned record by record up
to its last whole record, like rosbag2's ``AllowFallbackScan``; ``BagInfo.truncated`` then
says so. Missing, foreign and unreadable inputs raise :class:`BagError` naming the file
and what is wrong; so does a message that its schema cannot decode (damaged bytes).

:func:`verify` checks a bag's integrity as MCAP defines it: every chunk's CRC32 and the data
section's (``rw_bag`` does it before reading a bag; ``--no-crc`` skips it). A corrupt bag is
reported, never replayed or analysed as if it were whole.
"""

from __future__ import annotations

import pathlib
import struct
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field

import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import CRCValidationError, StreamReader, get_chunk_data_stream
from mcap_ros2.decoder import DecoderFactory

from rw_bag.cdr_compiled import compile_decoder, compile_layout

MCAP_MAGIC = b"\x89MCAP0\r\n"
SQLITE_MAGIC = b"SQLite format 3\x00"


class BagError(RuntimeError):
    """A bag that cannot be read; the message names the file and what is wrong."""


@dataclass
class TopicInfo:
    """One topic of a bag."""

    name: str
    type: str
    count: int = 0
    serialization_format: str = "cdr"
    qos_profiles: str = ""
    type_hash: str = ""


@dataclass
class BagInfo:
    """What ``rw_bag info`` shows: files, topics, counts and time range (ns)."""

    path: pathlib.Path
    files: list[pathlib.Path]
    topics: dict[str, TopicInfo] = field(default_factory=dict)
    start_ns: int = 0
    end_ns: int = 0
    size_b: int = 0
    profile: str = ""
    library: str = ""
    ros_distro: str = ""
    metadata_version: int | None = None
    truncated: bool = False
    problem: str = ""

    @property
    def message_count(self) -> int:
        """Messages over all topics."""
        return sum(t.count for t in self.topics.values())

    @property
    def duration_s(self) -> float:
        """Time from the first to the last message, s."""
        return max(0, self.end_ns - self.start_ns) * 1e-9


@dataclass(frozen=True)
class RawMessage:
    """One stored message: topic, type, times (ns) and the CDR bytes."""

    topic: str
    type: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes
    schema: Schema | None


def _bag_files(path: pathlib.Path) -> tuple[list[pathlib.Path], dict | None]:
    """The storage files of a bag dir or bare file, and its metadata.yaml content if any."""
    if not path.exists():
        raise BagError(f"{path}: no such bag (neither a directory nor a file)")
    if path.is_file():
        return [path], None
    meta_path = path / "metadata.yaml"
    if meta_path.exists():
        try:
            info = yaml.safe_load(meta_path.read_text())["rosbag2_bagfile_information"]
        except (yaml.YAMLError, TypeError, KeyError) as exc:
            raise BagError(f"{meta_path}: not a rosbag2 metadata file ({exc})") from None
        if info.get("storage_identifier") not in ("mcap", None):
            raise BagError(f"{meta_path}: storage {info.get('storage_identifier')!r} is not "
                           f"supported; only mcap bags are (convert with ros2 bag convert)")
        files = [path / pathlib.PurePath(p).name for p in info.get("relative_file_paths", [])]
        missing = [str(f) for f in files if not f.exists()]
        if missing:
            raise BagError(f"{meta_path}: lists storage files that are missing: {missing}")
        return files, info
    files = sorted(path.glob("*.mcap"), key=_split_index)
    if not files:
        raise BagError(f"{path}: directory has neither metadata.yaml nor any .mcap file")
    return files, None


def _split_index(path: pathlib.Path) -> tuple[int, str]:
    stem = path.stem
    tail = stem.rsplit("_", 1)[-1]
    return (int(tail) if tail.isdigit() else 0, stem)


def _check_magic(path: pathlib.Path) -> None:
    with open(path, "rb") as f:
        head = f.read(16)
    if head.startswith(SQLITE_MAGIC):
        raise BagError(f"{path}: an SQLite3 (.db3) bag; only MCAP is supported "
                       f"(ros2 bag convert it to mcap)")
    if not head.startswith(MCAP_MAGIC):
        raise BagError(f"{path}: not an MCAP file (starts with {head[:8]!r})")


class Bag:
    """An opened bag: :attr:`info` plus message iterators."""

    def __init__(self, path: str | pathlib.Path) -> None:
        """Open ``path`` (bag directory or .mcap file) and read its summary or scan it."""
        self.path = pathlib.Path(path)
        files, meta = _bag_files(self.path)
        for f in files:
            _check_magic(f)
        self.info = BagInfo(path=self.path, files=files, size_b=sum(f.stat().st_size for f in files))
        if meta is not None:
            self.info.metadata_version = meta.get("version")
            self.info.ros_distro = meta.get("ros_distro") or ""
        self._decoders: dict[int, object] = {}
        self._compiled: dict[int, object] = {}
        self._layouts: dict[int, object] = {}
        self._factory = DecoderFactory()
        for f in files:
            self._summarise(f)
        self._check_ros2()

    # --- summary ------------------------------------------------------------------------
    def _summarise(self, path: pathlib.Path) -> None:
        with open(path, "rb") as stream:
            reader = make_reader(stream)
            header = reader.get_header()
            self.info.profile = header.profile
            self.info.library = header.library
            try:
                summary = reader.get_summary()
            except (McapError, struct.error, EOFError, ValueError) as exc:
                summary, why = None, f"no readable summary ({exc})"
            else:
                why = "no summary section"
            if summary is None or summary.statistics is None:
                self._scan_summary(path, why)
                return
            stats = summary.statistics
            for cid, channel in summary.channels.items():
                schema = summary.schemas.get(channel.schema_id)
                topic = self._topic(channel, schema)
                topic.count += stats.channel_message_counts.get(cid, 0)
            self._time_range(stats.message_start_time, stats.message_end_time, stats.message_count)
            for meta in reader.iter_metadata():
                self._rosbag2_metadata(meta)

    def _scan_summary(self, path: pathlib.Path, why: str) -> None:
        """Count messages by scanning a file whose summary is missing (truncated file)."""
        first, last, n = None, 0, 0
        for schema, channel, message in _scan(path, self._note_problem, self._rosbag2_metadata):
            self._topic(channel, schema).count += 1
            first = message.log_time if first is None else min(first, message.log_time)
            last = max(last, message.log_time)
            n += 1
        self.info.truncated = True
        self.info.problem = f"{path}: {why}; {self.info.problem or 'scanned to the end'}"
        self._time_range(first or 0, last, n)

    def _note_problem(self, text: str) -> None:
        self.info.problem = text

    def _time_range(self, start: int, end: int, count: int) -> None:
        if not count:
            return
        if self.info.start_ns == 0 or start < self.info.start_ns:
            self.info.start_ns = start
        self.info.end_ns = max(self.info.end_ns, end)

    def _topic(self, channel: Channel, schema: Schema | None) -> TopicInfo:
        topic = self.info.topics.get(channel.topic)
        if topic is None:
            topic = TopicInfo(name=channel.topic, type=schema.name if schema else "",
                              serialization_format=channel.message_encoding,
                              qos_profiles=channel.metadata.get("offered_qos_profiles", ""),
                              type_hash=channel.metadata.get("topic_type_hash", ""))
            self.info.topics[channel.topic] = topic
        return topic

    def _rosbag2_metadata(self, record: Metadata) -> None:
        if record.name != "rosbag2":
            return
        text = record.metadata.get("serialized_metadata")
        if text:
            try:
                data = yaml.safe_load(text) or {}
            except yaml.YAMLError:
                return
            self.info.ros_distro = self.info.ros_distro or str(data.get("ros_distro") or "")
            self.info.metadata_version = self.info.metadata_version or data.get("version")
        elif "ROS_DISTRO" in record.metadata:
            self.info.ros_distro = self.info.ros_distro or record.metadata["ROS_DISTRO"]

    def _check_ros2(self) -> None:
        where = self.info.files[0]
        if self.info.profile not in ("ros2", ""):
            raise BagError(f"{where}: MCAP profile {self.info.profile!r} is not a ROS 2 bag "
                           f"(expected 'ros2')")
        foreign = {t.name: t.serialization_format for t in self.info.topics.values()
                   if t.serialization_format != "cdr"}
        if foreign:
            raise BagError(f"{where}: channels not encoded as ROS 2 CDR: {foreign}")

    # --- messages -----------------------------------------------------------------------
    def messages(self, topics: Iterable[str] | None = None, start_ns: int | None = None,
                 end_ns: int | None = None) -> Iterator[RawMessage]:
        """Raw messages of ``topics`` (all if None) with log time in [start_ns, end_ns), in storage order."""
        wanted = None if topics is None else set(topics)
        for path in self.info.files:
            if not self.info.truncated:
                indexed = _indexed_messages(path, wanted, start_ns, end_ns)
                if indexed is not None:
                    yield from indexed
                    continue
            for schema, channel, message in self._iter_file(path, wanted, start_ns, end_ns):
                yield RawMessage(channel.topic, schema.name if schema else "", message.log_time,
                                 message.publish_time, message.data, schema)

    def _iter_file(self, path: pathlib.Path, wanted: set[str] | None, start_ns: int | None,
                   end_ns: int | None):
        if self.info.truncated:
            lo = -1 if start_ns is None else start_ns
            hi = float("inf") if end_ns is None else end_ns
            for schema, channel, message in _scan(path):
                if (wanted is None or channel.topic in wanted) and lo <= message.log_time < hi:
                    yield schema, channel, message
            return
        with open(path, "rb") as stream:
            yield from make_reader(stream).iter_messages(topics=wanted, starting_at=start_ns,
                                                         ending_before=end_ns, log_time_order=False)

    def decode(self, message: RawMessage):
        """The message decoded from the bag's own schema (compiled decoder, else mcap_ros2)."""
        schema = message.schema
        if schema is None:
            raise BagError(f"{self.info.files[0]}: topic {message.topic} has no schema to decode with")
        if schema.id not in self._compiled:
            self._compiled[schema.id] = self._compile(schema)
        fast = self._compiled[schema.id]
        try:
            if fast is not None:
                decoded = fast(message.data)
                if decoded is not None:
                    return decoded
            return self.decode_mcap_ros2(message)
        except BagError:
            raise
        except Exception as exc:         # damaged bytes: struct.error, IndexError, UnicodeDecodeError
            raise BagError(f"{self.info.files[0]}: a {schema.name} message on {message.topic} (log time "
                           f"{message.log_time_ns} ns) cannot be decoded: {type(exc).__name__}: {exc}"
                           ) from None

    def _compile(self, schema: Schema):
        """The compiled decoder of ``schema`` (None: left to mcap_ros2); BagError for a broken schema."""
        if schema.encoding != "ros2msg":
            return None
        try:
            return compile_decoder(schema.name, schema.data.decode())
        except Exception as exc:        # a damaged schema text: UnicodeDecodeError, the parser's errors
            raise BagError(f"{self.info.files[0]}: schema {schema.name!r} cannot be read: "
                           f"{type(exc).__name__}: {exc}") from None

    def layout(self, message: RawMessage):
        """The layout function (rw_common.cdr.build_layout) of the message's schema, None if none."""
        schema = message.schema
        if schema is None or schema.encoding != "ros2msg":
            return None
        if schema.id not in self._layouts:
            try:
                self._layouts[schema.id] = compile_layout(schema.name, schema.data.decode())
            except Exception:            # a damaged schema: decode() names it
                self._layouts[schema.id] = None
        return self._layouts[schema.id]

    def decode_mcap_ros2(self, message: RawMessage):
        """The message decoded by mcap_ros2 itself from the bag's own schema."""
        schema = message.schema
        decoder = self._decoders.get(schema.id)
        if decoder is None:
            decoder = self._factory.decoder_for("cdr", schema)
            if decoder is None:
                raise BagError(f"{self.info.files[0]}: cannot decode schema {schema.name} "
                               f"(encoding {schema.encoding!r}; mcap_ros2 reads ros2msg only)")
            self._decoders[schema.id] = decoder
        return decoder(message.data)

    def decoded(self, topics: Iterable[str] | None = None):
        """(RawMessage, decoded message) pairs of ``topics``."""
        for message in self.messages(topics):
            yield message, self.decode(message)


_RECORD_HEAD = struct.Struct("<BQ")           # opcode, content length
_MESSAGE_HEAD = struct.Struct("<HIQQ")        # channel id, sequence, log time, publish time


def _indexed_messages(path: pathlib.Path, wanted: set[str] | None, start_ns: int | None,
                      end_ns: int | None) -> Iterator[RawMessage] | None:
    """Messages through the summary's chunk index (None if the file has none).

    Only the chunks that overlap the time window and hold a wanted channel are read; inside
    a chunk only the Message records of wanted channels become objects (mcap's reader makes
    one for every record, which is most of the reading time of a bag with many topics).
    """
    stream = open(path, "rb")  # noqa: SIM115 (closed by the generator)
    summary = make_reader(stream).get_summary()
    if summary is None or not summary.chunk_indexes:
        stream.close()
        return None
    lo = -1 if start_ns is None else start_ns
    hi = 1 << 64 if end_ns is None else end_ns
    channels = {cid: (ch.topic, summary.schemas.get(ch.schema_id)) for cid, ch in summary.channels.items()
                if wanted is None or ch.topic in wanted}

    def generate():
        with stream:
            for index in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
                if index.message_end_time < lo or index.message_start_time >= hi:
                    continue
                if index.message_index_offsets and not channels.keys() & index.message_index_offsets.keys():
                    continue
                stream.seek(index.chunk_start_offset + _RECORD_HEAD.size)
                chunk = Chunk.read(ReadDataStream(stream))
                data_stream, size = get_chunk_data_stream(chunk)
                yield from _chunk_messages(data_stream.read(size), channels, lo, hi)
    return generate()


def _chunk_messages(data: bytes, channels: dict, lo: int, hi: int) -> Iterator[RawMessage]:
    """The Message records of ``channels`` (id -> (topic, schema)) with log time in [lo, hi)."""
    pos, size = 0, len(data)
    while pos < size:
        opcode, length = _RECORD_HEAD.unpack_from(data, pos)
        pos += _RECORD_HEAD.size
        if opcode == Opcode.MESSAGE:
            cid, _, log_ns, pub_ns = _MESSAGE_HEAD.unpack_from(data, pos)
            entry = channels.get(cid)
            if entry is not None and lo <= log_ns < hi:
                topic, schema = entry
                yield RawMessage(topic, schema.name if schema else "", log_ns, pub_ns,
                                 data[pos + _MESSAGE_HEAD.size:pos + length], schema)
        pos += length


def _scan(path: pathlib.Path, on_problem=None, on_metadata=None):
    """Yield (schema, channel, message) record by record, stopping quietly at a cut-off end."""
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    with open(path, "rb") as stream:
        records = StreamReader(stream, skip_magic=False).records
        while True:
            try:
                record = next(records)
            except StopIteration:
                return
            except (McapError, struct.error, EOFError, ValueError, KeyError) as exc:
                if on_problem is not None:
                    on_problem(f"data ends early at byte {stream.tell()} of "
                               f"{path.stat().st_size} ({type(exc).__name__}); read up to there")
                return
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Message) and record.channel_id in channels:
                channel = channels[record.channel_id]
                yield schemas.get(channel.schema_id), channel, record
            elif isinstance(record, Metadata) and on_metadata is not None:
                on_metadata(record)
            elif isinstance(record, (Header, Footer)):
                continue


def open_bag(path: str | pathlib.Path) -> Bag:
    """Open a bag directory or a bare .mcap file."""
    try:
        return Bag(path)
    except BagError:
        raise
    except (McapError, struct.error, EOFError, ValueError, UnicodeDecodeError, KeyError, OSError) as exc:
        raise BagError(f"{path}: not a readable bag ({type(exc).__name__}: {exc})") from None


def verify(bag: Bag) -> None:
    """Check every chunk's CRC32 and the data section's CRC of ``bag``'s files; BagError when corrupt.

    A file cut off (no data end record: a killed recorder) is checked up to its last whole
    record, as it is read.
    """
    for path in bag.info.files:
        with open(path, "rb") as stream:
            records = StreamReader(stream, skip_magic=False, validate_crcs=True).records
            while True:
                try:
                    next(records)
                except StopIteration:
                    break
                except CRCValidationError as exc:
                    raise BagError(f"{path}: corrupt (CRC check failed near byte {stream.tell()}: {exc}); "
                                   "not read (rw_bag --no-crc reads it anyway)") from None
                except (McapError, struct.error, EOFError, ValueError, KeyError) as exc:
                    if bag.info.truncated:
                        break                  # the cut-off end, reported by info as truncated
                    raise BagError(f"{path}: corrupt at byte {stream.tell()} ({type(exc).__name__}: {exc})"
                                   ) from None

