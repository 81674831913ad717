"""LCM event logs (what contactd-logger, lcm-logger and contactd --replay
--lcm-log write), read with every length checked: the Python tools read logs
through this instead of the `lcm` package's EventLog, whose C reader trusts
the lengths a record states.

  for ev in lcmlog.events(path):          # ev.eventnum, ev.timestamp, ev.channel, ev.data
      ...
  lcmlog.LogError                          # "PATH: offset N: expected ..., got ..."

A record is: u32 sync word 0xEDA1DA01, i64 event number, i64 timestamp
(µs), i32 channel length, i32 data length, the channel, the data (all
big-endian). Only a regular file is opened (a FIFO or a device is refused
before anything is read), at most max_bytes of it (default 64 GiB), a
channel is 1..255 bytes, a record's data at most max_data (default 64 MiB)
and within the file. A file that ends inside a record's header or body is
an error naming the offset, unless truncated_ok (a recording cut short:
the complete records before it are kept, and `events` says so through the
iterator's `truncated` attribute).
"""
import os
import stat
import struct

SYNC = 0xEDA1DA01
HEADER = struct.Struct(">IqqII")
DEFAULT_MAX_BYTES = 64 << 30
DEFAULT_MAX_DATA = 64 << 20
CHANNEL_MAX = 255


class LogError(ValueError):
    """A log that is not one: the message names the file and the offset."""


class Event:
    __slots__ = ("eventnum", "timestamp", "channel", "data", "offset")

    def __init__(self, eventnum, timestamp, channel, data, offset):
        self.eventnum, self.timestamp, self.channel, self.data, self.offset = \
            eventnum, timestamp, channel, data, offset


def open_log(path, max_bytes=DEFAULT_MAX_BYTES):
    """The file object of a log, checked to be a regular file of at most
    max_bytes. Raises LogError (or OSError with the path) otherwise."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    except OSError as e:
        raise LogError(f"{path}: cannot open: {e.strerror}") from None
    st = os.fstat(fd)
    if not stat.S_ISREG(st.st_mode):
        os.close(fd)
        kind = "a directory" if stat.S_ISDIR(st.st_mode) else "a FIFO" if stat.S_ISFIFO(st.st_mode) else \
            "a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode) else "not a regular file"
        raise LogError(f"{path}: expected an LCM log (a regular file), got {kind}")
    if st.st_size > max_bytes:
        os.close(fd)
        raise LogError(f"{path}: expected an LCM log of at most {max_bytes} bytes, the file has {st.st_size}")
    os.set_blocking(fd, True)
    return os.fdopen(fd, "rb"), st.st_size


class events:
    """Iterator over a log's records (Event), checked as the module says."""

    def __init__(self, path, max_bytes=DEFAULT_MAX_BYTES, max_data=DEFAULT_MAX_DATA, truncated_ok=False):
        self.path, self.max_data, self.truncated_ok = path, max_data, truncated_ok
        self.f, self.size = open_log(path, max_bytes)
        self.offset = 0
        self.truncated = None     # the offset a cut-short recording ends at
        self.count = 0

    def __iter__(self):
        return self

    def _fail(self, what):
        self.f.close()
        raise LogError(f"{self.path}: offset {self.offset}: {what}")

    def _cut(self, what):
        if self.truncated_ok:
            self.truncated = self.offset
            self.f.close()
            raise StopIteration
        self._fail(what)

    def __next__(self):
        if self.offset == self.size:
            self.f.close()
            raise StopIteration
        h = self.f.read(HEADER.size)
        if len(h) < HEADER.size:
            self._cut(f"the file ends inside a record header ({len(h)} of {HEADER.size} bytes)")
        sync, num, ts, clen, dlen = HEADER.unpack(h)
        if sync != SYNC:
            self._fail(f"expected the record sync word 0xEDA1DA01, got 0x{sync:08X} (not an LCM log?)")
        if not 1 <= clen <= CHANNEL_MAX:
            self._fail(f"expected a channel length 1..{CHANNEL_MAX}, got {clen if clen < 1 << 31 else clen - (1 << 32)}")
        if dlen > self.max_data:
            self._fail(f"expected at most {self.max_data} data bytes in a record, got "
                       f"{dlen if dlen < 1 << 31 else dlen - (1 << 32)}")
        left = self.size - self.offset - HEADER.size
        if clen + dlen > left:
            self._cut(f"a record of {clen + dlen} bytes, the file has {left} left")
        ch = self.f.read(clen)
        data = self.f.read(dlen)
        if len(ch) != clen or len(data) != dlen:
            self._cut("the file ended while it was read")
        ev = Event(num, ts, ch.decode("latin-1"), data, self.offset)
        self.offset += HEADER.size + clen + dlen
        self.count += 1
        return ev


def write(path, records):
    """Writes (channel, data[, timestamp]) records as an LCM log (tests)."""
    with open(path, "wb") as f:
        for i, r in enumerate(records):
            ch, data = r[0].encode(), bytes(r[1])
            ts = r[2] if len(r) > 2 else 1000000 + i
            f.write(HEADER.pack(SYNC, i, ts, len(ch), len(data)) + ch + data)
