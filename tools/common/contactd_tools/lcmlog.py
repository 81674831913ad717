"""A checked reader of LCM logs (lcm-logger's, or `contactd --replay
--lcm-log`'s) for the tools.

Log(path) maps the file and indexes its events with lcmlog_index.c
(loaded through ctypes from build/lib): every event's log time (the
logger's receive time, or the tick time in a replay's log), channel, and
where its data is. Events are typed by the fingerprint their data starts
with, so a message is taken for what it is, whatever its channel. Nothing
is decoded until asked; a damaged region is skipped and counted, and a file
that is not an LCM log is refused with one line (LogError), never a
traceback.
"""
import ctypes
import mmap
import os
import stat

import numpy as np

from . import REPO

SYNC = b"\xed\xa1\xda\x01"
MAX_CHANNELS = 4096


class LogError(Exception):
    """One line: what is wrong with the log, naming the file."""


class _Stats(ctypes.Structure):
    _fields_ = [("skipped_bytes", ctypes.c_int64), ("damaged", ctypes.c_int64), ("truncated_at", ctypes.c_int64),
                ("first_damage", ctypes.c_int64), ("nchannels", ctypes.c_int32), ("channels_full", ctypes.c_int32)]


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


def fingerprint(cls):
    """The 8-byte fingerprint an encoded cls starts with, as an integer."""
    return int.from_bytes(cls._get_packed_fingerprint(), "big")


class Log:
    """The events of one LCM log. ts (µs), chan (index into channels),
    off and size (of each event's data) and fp (the data's first 8 bytes,
    0 when shorter) are numpy arrays in log order."""

    def __init__(self, path):
        self.path = path
        try:
            st = os.stat(path)
        except OSError as e:
            raise LogError(f"{path}: {e.strerror.lower() if e.strerror else e}")
        if not stat.S_ISREG(st.st_mode):
            raise LogError(f"{path}: not a regular file (an LCM log is a file)")
        if st.st_size == 0:
            raise LogError(f"{path}: empty file")
        try:
            self._fh = open(path, "rb")
        except OSError as e:
            raise LogError(f"{path}: cannot read: {e.strerror}")
        if self._fh.read(4) != SYNC:
            self._fh.close()
            raise LogError(f"{path}: not an LCM log (it does not start with an LCM event)")
        self._mm = mmap.mmap(self._fh.fileno(), 0, access=mmap.ACCESS_READ)
        self.buf = np.frombuffer(self._mm, dtype=np.uint8)
        lib = _library()
        addr = self.buf.ctypes.data
        stats = _Stats()
        n = lib.lcmlog_index(addr, len(self.buf), 0, None, None, None, None, None, None, 0, ctypes.byref(stats))
        self.ts = np.empty(n, np.int64)
        self.chan = np.empty(n, np.int32)
        self.off = np.empty(n, np.int64)
        self.size = np.empty(n, np.int32)
        coff = np.empty(MAX_CHANNELS, np.int64)
        clen = np.empty(MAX_CHANNELS, np.int32)
        m = lib.lcmlog_index(addr, len(self.buf), max(n, 1), self.ts.ctypes.data, self.chan.ctypes.data,
                             self.off.ctypes.data, self.size.ctypes.data, coff.ctypes.data, clen.ctypes.data,
                             MAX_CHANNELS, ctypes.byref(stats))
        if m != n:
            raise LogError(f"{path}: changed while being read")
        if stats.channels_full:
            raise LogError(f"{path}: more than {MAX_CHANNELS} channels: not a log of contactd")
        self.channels = [bytes(self._mm[coff[c]:coff[c] + clen[c]]).decode("utf-8", "replace")
                         for c in range(stats.nchannels)]
        self.damaged, self.skipped_bytes = int(stats.damaged), int(stats.skipped_bytes)
        self.truncated_at = int(stats.truncated_at)
        self.first_damage = int(stats.first_damage)
        self.fp = np.zeros(n, np.uint64)
        full = self.size >= 8
        if full.any():
            idx = self.off[full, None] + np.arange(8)
            self.fp[full] = self.buf[idx].copy().view(">u8")[:, 0]
        if n == 0:
            raise LogError(f"{path}: no complete LCM event" + (f" ({self.problems()})" if self.problems() else ""))

    def __len__(self):
        return len(self.ts)

    def data(self, i):
        """The data of event i (bytes)."""
        o = int(self.off[i])
        return self._mm[o:o + int(self.size[i])]

    def channel_id(self, name):
        try:
            return self.channels.index(name)
        except ValueError:
            return -1

    def events_of(self, cls, channel=None):
        """Indices of the events whose data is a cls (by fingerprint), on
        CHANNEL when given."""
        sel = self.fp == np.uint64(fingerprint(cls))
        if channel is not None:
            sel &= self.chan == self.channel_id(channel)
        return np.flatnonzero(sel)

    def channels_of(self, cls):
        """{channel: count} of the events carrying a cls."""
        idx = self.events_of(cls)
        ids, counts = np.unique(self.chan[idx], return_counts=True)
        return {self.channels[i]: int(c) for i, c in zip(ids, counts) if i >= 0}

    def problems(self):
        """What the index skipped, as a phrase ("" when nothing)."""
        out = []
        if self.damaged:
            out.append(f"{self.damaged} damaged region(s) from byte {self.first_damage}, {self.skipped_bytes} bytes "
                       "skipped")
        if self.truncated_at >= 0:
            out.append(f"an incomplete last event at byte {self.truncated_at} ignored")
        return "; ".join(out)

    def close(self):
        self.buf = None
        try:
            self._mm.close()
        except (BufferError, ValueError):
            pass    # numpy views still alive: the map goes with them
        self._fh.close()
