"""The two Foxglove messages contactd-export writes at every frame
(foxglove.FrameTransforms and a foxglove.SceneUpdate of arrows), encoded
straight to protobuf's wire format: the generated classes take ~100 µs to
build one transform tree, which alone would make a 30 s log's export take
longer than the goal of 50 times real time. Every other message goes
through the generated classes (foxglove-schemas-protobuf); the export's
test decodes these with the official decoder against the same schemas.

Field numbers are those of Foxglove's .proto files (foxglove.FrameTransform:
timestamp 1, parent_frame_id 2, child_frame_id 3, translation 4, rotation 5;
Vector3 x y z 1-3; Quaternion x y z w 1-4; google.protobuf.Timestamp seconds
1, nanos 2; SceneUpdate deletions 1, entities 2; SceneEntity timestamp 1,
frame_id 2, id 3, frame_locked 5, arrows 7; ArrowPrimitive pose 1,
shaft_length 2, shaft_diameter 3, head_length 4, head_diameter 5, color 6;
Pose position 1, orientation 2; Color r g b a 1-4; SceneEntityDeletion
timestamp 1, type 2). Doubles are written even when zero: a reader takes an
explicit default as the default.
"""
import struct

_D = struct.Struct("<d")
_V3 = struct.Struct("<BdBdBd")
_Q = struct.Struct("<BdBdBdBd")


def varint(n):
    out = bytearray()
    n &= (1 << 64) - 1
    while True:
        b = n & 0x7F
        n >>= 7
        if n:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def key(field, wire):
    return varint(field << 3 | wire)


def ld(field, payload):
    """A length-delimited field (a message, a string, bytes)."""
    return key(field, 2) + varint(len(payload)) + payload


def timestamp(field, ns):
    s, n = divmod(int(ns), 1_000_000_000)
    body = (key(1, 0) + varint(s) if s else b"") + (key(2, 0) + varint(n) if n else b"")
    return ld(field, body)


def vector3(field, x, y, z):
    return ld(field, _V3.pack(0x09, x, 0x11, y, 0x19, z))


def quaternion(field, x, y, z, w):
    return ld(field, _Q.pack(0x09, x, 0x11, y, 0x19, z, 0x21, w))


def color(field, r, g, b, a):
    return ld(field, _Q.pack(0x09, r, 0x11, g, 0x19, b, 0x21, a))


# A transform's translation and rotation: Vector3 (field 4, 27 bytes) and
# Quaternion (field 5, 36 bytes), each double tagged, in one pack.
_TR = struct.Struct("<BBBdBdBdBBBdBdBdBd")


class TransformTree:
    """foxglove.FrameTransforms of a fixed list of (parent, child) frames.
    Everything but the numbers and the timestamp is built once."""

    def __init__(self, pairs):
        self.names = [ld(2, p.encode()) + ld(3, c.encode()) for p, c in pairs]
        self._len = {}

    def encode(self, ns, translations, quaternions):
        """translations: k x 3, quaternions: k x 4 (x y z w), as lists."""
        ts = timestamp(1, ns)
        out = []
        pack = _TR.pack
        for names, t, q in zip(self.names, translations, quaternions):
            n = len(ts) + len(names) + 67
            head = self._len.get(n)
            if head is None:
                head = self._len[n] = b"\x0a" + varint(n)
            out.append(head + ts + names + pack(0x22, 27, 0x09, t[0], 0x11, t[1], 0x19, t[2], 0x2a, 36, 0x09, q[0],
                                                0x11, q[1], 0x19, q[2], 0x21, q[3]))
        return b"".join(out)


def arrow(position, orientation, shaft_length, shaft_diameter, head_length, head_diameter, rgba):
    pose = ld(1, vector3(1, *position) + quaternion(2, *orientation))
    return ld(7, pose + b"\x11" + _D.pack(shaft_length) + b"\x19" + _D.pack(shaft_diameter) +
              b"\x21" + _D.pack(head_length) + b"\x29" + _D.pack(head_diameter) + color(6, *rgba))


def entity(ns, frame_id, ident, arrows):
    """A SceneEntity (field 2 of SceneUpdate) holding arrows (each from arrow())."""
    return ld(2, timestamp(1, ns) + ld(2, frame_id.encode()) + ld(3, ident.encode()) + b"".join(arrows))


def delete_all(ns):
    """SceneEntityDeletion of type ALL (1), field 1 of SceneUpdate."""
    return ld(1, timestamp(1, ns) + key(2, 0) + varint(1))
