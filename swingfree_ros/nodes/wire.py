"""Servo-rate messages serialized once and patched per publication.

Building a ROS message in Python and converting it for every publication costs
several times more than publishing bytes (rclpy's ``Publisher.publish`` takes
serialized bytes as they are).  A :class:`Template` serializes the message once
with distinct marker values in the fields that change and finds their byte
offsets; a publication then writes the header stamp and those doubles in place.
The layout is the one rclpy's own serializer produced, so it is exactly what the
subscribers expect; ``swingfree_ros`` tests deserialize patched templates with
rclpy to prove it.
"""
import struct

from rclpy.serialization import serialize_message

_DOUBLE = struct.Struct('<d')
_STAMP = struct.Struct('<iI')
# CDR: 4 bytes of encapsulation header, then the message; a Header is its first field.
_STAMP_OFFSET = 4
_MARKER_SEC, _MARKER_NANOSEC = 0x5A5A5A5A, 0x3C3C3C3C


def _marker(index):
    """A double that no real field holds (and whose bytes occur nowhere else)."""
    return -1.2345678901234567e-300 * (index + 3)


class Template:
    """A message whose stamp (if stamped) and chosen float64 fields change per publication.

    ``build(markers)`` returns the message with ``markers[i]`` in the i-th changing
    field (a list of doubles).  ``bytes_for(stamp_ns, values)`` gives the serialized
    message with the values in place.
    """

    def __init__(self, build, count, stamped=True):
        markers = [_marker(i) for i in range(count)]
        message = build(markers)
        if stamped:
            message.header.stamp.sec = _MARKER_SEC
            message.header.stamp.nanosec = _MARKER_NANOSEC
        self._buffer = bytearray(serialize_message(message))
        if stamped and _STAMP.unpack_from(self._buffer, _STAMP_OFFSET) != (
                _MARKER_SEC, _MARKER_NANOSEC):
            raise ValueError('the message does not start with a header stamp')
        self._stamped = stamped
        self._offsets = []
        for value in markers:
            pattern = _DOUBLE.pack(value)
            offset = self._buffer.find(pattern)
            if offset < 0 or self._buffer.find(pattern, offset + 1) >= 0:
                raise ValueError('a changing field is not a unique float64 of the message')
            self._offsets.append(offset)

    def bytes_for(self, stamp_ns, values):
        """The serialized message stamped ``stamp_ns`` (ns) with ``values`` in place."""
        buffer = self._buffer
        if self._stamped:
            _STAMP.pack_into(buffer, _STAMP_OFFSET, *divmod(int(stamp_ns), 1_000_000_000))
        pack = _DOUBLE.pack_into
        for offset, value in zip(self._offsets, values):
            pack(buffer, offset, value)
        return bytes(buffer)
