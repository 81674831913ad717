"""LCM event logs (what contactd-logger, lcm-logger and contactd --replay
--lcm-log write), read with every length checked: the one log reader of
contactd's Python programs (the view, the export, the plots, the demo's
summary, the tests), instead of the `lcm` package's EventLog, whose C
reader trusts the lengths a record states.

A record is: u32 sync word 0xEDA1DA01, i64 event number, i64 timestamp
(µs), i32 channel length, i32 data length, the channel, the data (all
big-endian). Only a regular file is opened (a FIFO or a device is refused
before anything is read), at most max_bytes of it (default 64 GiB). The
file is mapped and indexed by wire/lcmlog_index.c (build/lib/
libcontactd_lcmlog.so, through ctypes: a 30 s log's 260 000 records in
0.1 s, where a loop in Python takes a second): a channel is 1..255 bytes,
a record's data at most 64 MiB and within the file; a damaged region is
skipped up to the next sync word and counted, a record the file ends
inside is noted.

Two ways to read, the same checks:

  log = lcmlog.Log(path)          # the index as numpy columns: ts, chan, off, size, fp
  log.events_of(residual_t)       # indices of the records that carry a residual_t
  log.data(i), log.problems()     # a record's bytes; what was skipped, as a phrase

  for ev in lcmlog.events(path):  # ev.eventnum, ev.timestamp, ev.channel, ev.data, ev.offset
      ...                         # strict: damage ends it with LogError

  lcmlog.LogError                 # one line: "PATH: offset N: expected ..., got ..."

Channel names are latin-1 strings (any bytes read back as they were).
"""
import ctypes
import mmap
import os
import stat
import struct

import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SYNC = 0xEDA1DA01
HEADER = struct.Struct(">IqqII")
DEFAULT_MAX_BYTES = 64 << 30
MAX_DATA = 64 << 20          # as wire/lcmlog_index.c
CHANNEL_MAX = 255
MAX_CHANNELS = 4096
# What the index found at the first damage (lcmlog_index.c's LCMLOG_*).
_BAD_SYNC, _BAD_CHANNEL_LEN, _BAD_DATA_LEN, _PAST_END = 1, 2, 3, 4


class LogError(ValueError):
    """A log that is not one: one line naming the file (and the offset)."""


class Event:
    __slots__ = ("eventnum", "timestamp", "channel", "data", "offset")

    def __init__(self, eventnum, timestamp, channel, data, offset):
        self.eventnum, self.timestamp, self.channel, self.data, self.offset = \
            eventnum, timestamp, channel, data, offset


class _Stats(ctypes.Structure):
    _fields_ = [("skipped_bytes", ctypes.c_int64), ("damaged", ctypes.c_int64), ("truncated_at", ctypes.c_int64),
                ("first_damage", ctypes.c_int64), ("first_value", ctypes.c_int64), ("first_why", ctypes.c_int32),
                ("nchannels", ctypes.c_int32), ("channels_full", ctypes.c_int32)]


_lib = None


def _library():
    global _lib
    if _lib is None:
        path = os.path.join(REPO, "build", "lib", "libcontactd_lcmlog.so")
        try:
            lib = ctypes.CDLL(path)
        except OSError as e:
            raise LogError(f"{path}: cannot load the LCM log index ({e}); run make")
        P = ctypes.c_void_p
        lib.lcmlog_index.argtypes = [P, ctypes.c_size_t, ctypes.c_long, P, P, P, P, P, P, ctypes.c_int32,
                                     ctypes.POINTER(_Stats)]
        lib.lcmlog_index.restype = ctypes.c_long
        _lib = lib
    return _lib


def open_log(path, max_bytes=DEFAULT_MAX_BYTES):
    """The file object of a log and its size, checked to be a regular file of
    at most max_bytes (opened without blocking, so a FIFO put in its place
    cannot hang the reader). Raises LogError otherwise."""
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


def fingerprint(cls):
    """The 8-byte fingerprint an encoded cls starts with, as an integer."""
    return int.from_bytes(cls._get_packed_fingerprint(), "big")


class Log:
    """The records of one LCM log. ts (µs, the logger's time), chan (index
    into channels), off and size (of each record's data) and fp (the data's
    first 8 bytes, 0 when shorter) are numpy arrays in log order. Records
    are typed by the fingerprint their data starts with, so a message is
    taken for what it is, whatever its channel; nothing is decoded until
    asked."""

    def __init__(self, path, max_bytes=DEFAULT_MAX_BYTES):
        self.path = path
        self._fh, size = open_log(path, max_bytes)
        if size == 0:
            self._fh.close()
            raise LogError(f"{path}: empty file")
        if self._fh.read(4) != SYNC.to_bytes(4, "big"):
            self._fh.close()
            raise LogError(f"{path}: not an LCM log (offset 0 is not the record sync word)")
        self._mm = mmap.mmap(self._fh.fileno(), 0, access=mmap.ACCESS_READ)
        self.buf = np.frombuffer(self._mm, dtype=np.uint8)
        lib = _library()
        addr = self.buf.ctypes.data
        st = _Stats()
        n = lib.lcmlog_index(addr, len(self.buf), 0, None, None, None, None, None, None, 0, ctypes.byref(st))
        self.ts = np.empty(n, np.int64)
        self.chan = np.empty(n, np.int32)
        self.off = np.empty(n, np.int64)
        self.size = np.empty(n, np.int32)
        coff = np.empty(MAX_CHANNELS, np.int64)
        self._clen = np.empty(MAX_CHANNELS, np.int32)
        m = lib.lcmlog_index(addr, len(self.buf), max(n, 1), self.ts.ctypes.data, self.chan.ctypes.data,
                             self.off.ctypes.data, self.size.ctypes.data, coff.ctypes.data, self._clen.ctypes.data,
                             MAX_CHANNELS, ctypes.byref(st))
        if m != n:
            raise LogError(f"{path}: changed while being read")
        if st.channels_full:
            raise LogError(f"{path}: more than {MAX_CHANNELS} channels: not a log of contactd")
        self.channels = [bytes(self._mm[coff[c]:coff[c] + self._clen[c]]).decode("latin-1")
                         for c in range(st.nchannels)]
        self.damaged, self.skipped_bytes = int(st.damaged), int(st.skipped_bytes)
        self.truncated_at = int(st.truncated_at)
        self.first_damage = int(st.first_damage)
        self._first_why, self._first_value = int(st.first_why), int(st.first_value)
        self.fp = np.zeros(n, np.uint64)
        full = self.size >= 8
        if full.any():
            idx = self.off[full, None] + np.arange(8)
            self.fp[full] = self.buf[idx].copy().view(">u8")[:, 0]
        if n == 0:
            raise LogError(f"{path}: no complete LCM record" + (f" ({self.problems()})" if self.problems() else ""))

    def __len__(self):
        return len(self.ts)

    def data(self, i):
        """The data of record i (bytes)."""
        o = int(self.off[i])
        return self._mm[o:o + int(self.size[i])]

    def record_offset(self, i):
        """Where record i's header is in the file."""
        return int(self.off[i]) - HEADER.size - int(self._clen[self.chan[i]])

    def eventnum(self, i):
        """The event number the writer gave record i."""
        o = self.record_offset(i) + 4
        return int.from_bytes(self._mm[o:o + 8], "big", signed=True)

    def channel_id(self, name):
        try:
            return self.channels.index(name)
        except ValueError:
            return -1

    def events_of(self, cls, channel=None):
        """Indices of the records whose data is a cls (by fingerprint), on
        CHANNEL when given."""
        sel = self.fp == np.uint64(fingerprint(cls))
        if channel is not None:
            sel &= self.chan == self.channel_id(channel)
        return np.flatnonzero(sel)

    def channels_of(self, cls):
        """{channel: count} of the records carrying a cls."""
        idx = self.events_of(cls)
        ids, counts = np.unique(self.chan[idx], return_counts=True)
        return {self.channels[i]: int(c) for i, c in zip(ids, counts) if i >= 0}

    def first_damage_why(self):
        """What was wrong at the first damaged place ("" when none)."""
        w, v = self._first_why, self._first_value
        if w == _BAD_SYNC:
            return f"expected the record sync word 0x{SYNC:08X}, got 0x{v:08X}"
        if w == _BAD_CHANNEL_LEN:
            return f"expected a channel length 1..{CHANNEL_MAX}, got {v}"
        if w == _BAD_DATA_LEN:
            return f"expected at most {MAX_DATA} data bytes in a record, got {v}"
        if w == _PAST_END:
            return f"a record of {v} bytes runs past the next record"
        return ""

    def problems(self):
        """What the index skipped, as a phrase ("" when nothing)."""
        out = []
        if self.damaged:
            out.append(f"{self.damaged} damaged region(s) from byte {self.first_damage} "
                       f"({self.first_damage_why()}), {self.skipped_bytes} bytes skipped")
        if self.truncated_at >= 0:
            out.append(f"an incomplete last record at byte {self.truncated_at} ignored")
        return "; ".join(out)

    def close(self):
        self.buf = None
        try:
            self._mm.close()
        except (BufferError, ValueError):
            pass    # numpy views still alive: the map goes with them
        self._fh.close()


class events:
    """The records of a log in order (Event), strictly: at the first damage
    the iteration ends with LogError naming the offset and what was found
    there, after the sound records before it. A file that ends inside a
    record is such an error too, unless truncated_ok (a recording cut
    short: the records before it are kept, and `truncated` is the offset it
    ends at)."""

    def __init__(self, path, max_bytes=DEFAULT_MAX_BYTES, truncated_ok=False):
        self.path, self.truncated_ok = path, truncated_ok
        self.log = Log(path, max_bytes)
        self.truncated = None
        self.count = 0
        self._i = 0
        self._end = len(self.log)
        if self.log.first_damage >= 0:
            self._end = int(np.searchsorted(self.log.off, self.log.first_damage))

    def __iter__(self):
        return self

    def __next__(self):
        lg = self.log
        if self._i < self._end:
            i = self._i
            self._i += 1
            self.count += 1
            return Event(lg.eventnum(i), int(lg.ts[i]), lg.channels[lg.chan[i]], bytes(lg.data(i)),
                         lg.record_offset(i))
        if lg.first_damage >= 0:
            raise LogError(f"{self.path}: offset {lg.first_damage}: {lg.first_damage_why()}")
        if lg.truncated_at >= 0:
            if not self.truncated_ok:
                raise LogError(f"{self.path}: offset {lg.truncated_at}: the file ends inside a record")
            self.truncated = lg.truncated_at
        raise StopIteration


def write(path, records):
    """Writes (channel, data[, timestamp]) records as an LCM log (tests)."""
    with open(path, "wb") as f:
        for i, r in enumerate(records):
            ch, data = r[0].encode(), bytes(r[1])
            ts = r[2] if len(r) > 2 else 1000000 + i
            f.write(HEADER.pack(SYNC, i, ts, len(ch), len(data)) + ch + data)
