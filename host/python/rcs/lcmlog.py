"""Reader of the LCM event log format written by lcm-logger: the one Python
reader of the project (rcs.log decodes on top of it; host/tools/analyze_run.py
and the tests import this file directly, it needs nothing but the standard
library).

Each event is, big-endian:
    uint32 sync word 0xEDA1DA01, int64 event number, int64 timestamp (us),
    int32 channel length, int32 data length, channel bytes, data bytes.

    reader = LogReader("run.lcmlog")
    for ev in reader:                  # Event(event_number, timestamp_us, channel, data)
        ...
    reader.event_number_gaps           # [(previous, next), ...] where next != previous + 1

Every problem is a LogError carrying the byte offset of the event at fault.
Only liblcm's start-up check (channel LCM_SELF_TEST) is skipped; it is counted.
"""
import os
import struct
import warnings
from typing import NamedTuple

SYNC_WORD = 0xEDA1DA01
HEADER = struct.Struct(">Iqqii")
SELF_TEST_CHANNEL = "LCM_SELF_TEST"
# liblcm limits channel names to 63 bytes; allow some slack before calling a
# length absurd. Data: LCM messages are far below this; a larger value means the
# header is garbage, and reading on would try to allocate it.
MAX_CHANNEL_LEN = 1024
MAX_DATA_LEN = 256 << 20
CHUNK = 1 << 20


class LogError(Exception):
    """A log that cannot be read as it is. `offset` is the byte offset of the
    event at fault, `events_read` how many events were read before it."""

    def __init__(self, path, offset, message, events_read=0):
        self.path, self.offset, self.events_read = path, offset, events_read
        where = f"byte {offset}: " if offset is not None else ""
        super().__init__(f"{path}: {where}{message}")


class LogTruncatedWarning(UserWarning):
    pass


class Event(NamedTuple):
    event_number: int
    timestamp_us: int
    channel: str
    data: bytes


class LogReader:
    """Iterates over the events of one log file (once per iteration).

    strict=True raises LogError on a truncated last event; strict=False stops
    there with a LogTruncatedWarning and records it in `truncated`.
    `progress(offset, size)` is called about every 1 MiB read, if given.
    After (or during) iteration: events_read (events yielded, self-test excluded),
    self_test_skipped, event_number_gaps, first/last_event_number, truncated.
    """

    def __init__(self, path, strict=True, progress=None):
        self.path, self.strict, self.progress = str(path), strict, progress
        self._reset()

    def _reset(self):
        self.events_read = 0
        self.self_test_skipped = 0
        self.event_number_gaps = []
        self.first_event_number = None
        self.last_event_number = None
        self.truncated = None          # message of the truncated tail, if any
        self.size = 0

    def __iter__(self):
        self._reset()
        try:
            f = open(self.path, "rb")
        except FileNotFoundError:
            raise LogError(self.path, None, "no such log file") from None
        except OSError as e:
            raise LogError(self.path, None, f"cannot open log: {e.strerror}") from None
        with f:
            self.size = os.fstat(f.fileno()).st_size
            if self.size == 0:
                raise LogError(self.path, 0, "empty log file")
            yield from self._events(f)

    def _events(self, f):
        # The file is read in chunks of CHUNK bytes and parsed in place: buf
        # holds the file's bytes from `base` on, pos is the next event's.
        buf, base, pos, next_report = b"", 0, 0, 1 << 20
        names = {}
        while True:
            offset = base + pos
            if len(buf) - pos < HEADER.size:
                buf, base, pos = buf[pos:] + f.read(max(CHUNK, HEADER.size)), offset, 0
                if not buf:
                    return
                if len(buf) < HEADER.size:
                    self._truncated(offset, f"event header cut after {len(buf)} of {HEADER.size} bytes")
                    return
            sync, number, timestamp, chan_len, data_len = HEADER.unpack_from(buf, pos)
            if sync != SYNC_WORD:
                raise LogError(self.path, offset,
                               f"bad sync word 0x{sync:08X} (expected 0x{SYNC_WORD:08X}): corrupt log, "
                               f"{self.events_read} events read before it", self.events_read)
            if not 0 < chan_len <= MAX_CHANNEL_LEN or not 0 <= data_len <= MAX_DATA_LEN:
                raise LogError(self.path, offset,
                               f"absurd lengths (channel {chan_len}, data {data_len} bytes): corrupt log, "
                               f"{self.events_read} events read before it", self.events_read)
            size = HEADER.size + chan_len + data_len
            if len(buf) - pos < size:
                buf, base, pos = buf[pos:] + f.read(max(CHUNK, size)), offset, 0
                if len(buf) < size:
                    self._truncated(offset, f"event {number} cut after {len(buf) - HEADER.size} of "
                                            f"{chan_len + data_len} channel+data bytes")
                    return
            start = pos + HEADER.size
            raw = buf[start:start + chan_len]
            channel = names.get(raw)
            if channel is None:
                try:
                    channel = names[raw] = raw.decode("utf-8")
                except UnicodeDecodeError:
                    raise LogError(self.path, offset, "channel name is not UTF-8: corrupt log",
                                   self.events_read) from None
            # Gaps are judged on every event, the self-test included, since it
            # took a number too.
            if self.last_event_number is None:
                self.first_event_number = number
            elif number != self.last_event_number + 1:
                self.event_number_gaps.append((self.last_event_number, number))
            self.last_event_number = number
            pos += size
            if self.progress and base + pos >= next_report:
                self.progress(base + pos, self.size)
                next_report = base + pos + (1 << 20)
            if channel == SELF_TEST_CHANNEL:
                self.self_test_skipped += 1
                continue
            self.events_read += 1
            yield Event(number, timestamp, channel, buf[start + chan_len:start + chan_len + data_len])

    def _truncated(self, offset, what):
        message = (f"truncated last event ({what}; file ends at byte {self.size}), "
                   f"{self.events_read} events read before it")
        if self.strict:
            raise LogError(self.path, offset, message, self.events_read)
        self.truncated = f"byte {offset}: {message}"
        warnings.warn(f"{self.path}: {self.truncated}; stopping there", LogTruncatedWarning, stacklevel=3)


def read_events(path, strict=True):
    """All events of a log as a list (see LogReader)."""
    return list(LogReader(path, strict=strict))
