#!/usr/bin/env python3
"""Writes the small seed corpus of the MAVLink fuzzers into corpus/ (committed; rerun only to change
it). Independent of the C++ code on purpose: its CRC and signatures come from Python's hashlib and a
separate CRC routine, so the seeds also cross-check the implementation under test."""
import hashlib
import os
import struct

HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus")
KEY = bytes(range(32))  # the fuzz key of signed_fuzz.cpp
CRC_EXTRA = {0: 50, 1: 124, 30: 39, 76: 152, 77: 143, 84: 143, 253: 83, 331: 91, 111: 34}


def crc(data, c=0xFFFF):
    for b in data:
        t = b ^ (c & 0xFF)
        t = (t ^ (t << 4)) & 0xFF
        c = ((c >> 8) ^ (t << 8) ^ (t << 3) ^ (t >> 4)) & 0xFFFF
    return c


def v2(msgid, payload, seq=0, sysid=1, compid=1, incompat=0, trim=True, sign=None):
    if trim:
        while len(payload) > 1 and payload[-1] == 0:
            payload = payload[:-1]
    if sign is not None:
        incompat |= 1
    hdr = bytes([0xFD, len(payload), incompat, 0, seq, sysid, compid]) + msgid.to_bytes(3, "little")
    body = hdr + payload
    frame = body + struct.pack("<H", crc(body[1:] + bytes([CRC_EXTRA.get(msgid, 0)])))
    if sign is not None:
        link, ts = sign
        tail = bytes([link]) + ts.to_bytes(6, "little")
        frame += tail + hashlib.sha256(KEY + frame + tail).digest()[:6]
    return frame


def v1(msgid, payload, seq=0):
    body = bytes([0xFE, len(payload), seq, 1, 1, msgid]) + payload
    return body + struct.pack("<H", crc(body[1:] + bytes([CRC_EXTRA[msgid]])))


hb = struct.pack("<IBBBBB", 0x12345678, 2, 12, 0x81, 4, 3)
att = struct.pack("<I6f", 1234, 0.1, -0.2, 3.0, 0.0, 0.0, 0.0)
cmd = struct.pack("<7fHBBB", 1, 0, 0, 0, 0, 0, 0, 400, 1, 1, 0)
ack = struct.pack("<HBBiBB", 400, 0, 0, 0, 255, 190)
text = bytes([6]) + b"GATSBI seed".ljust(50, b"\0") + struct.pack("<HB", 0, 0)
odo = struct.pack("<Q3f4f6f21f21fBBBBb", 1, 1, 2, 3, 1, 0, 0, 0, *([0.5] * 6), *([0.01] * 21), *([0.02] * 21), 1, 12, 3, 2, 95)
tsync = struct.pack("<qqBB", 0, 123456789, 1, 1)

seeds = {
    "v2_heartbeat.bin": v2(0, hb),
    "v1_heartbeat.bin": v1(0, hb, seq=5),
    "v2_trimmed_attitude.bin": v2(30, att),
    "v2_command_pair.bin": v2(76, cmd) + v2(77, ack, seq=1),
    "v2_statustext.bin": v2(253, text),
    "v2_timesync.bin": v2(111, tsync),
    "v2_odometry_233.bin": v2(331, odo),
    "v2_odometry_232.bin": v2(331, odo[:232], trim=False),
    "signed_heartbeats.bin": v2(0, hb, sign=(7, 1000)) + v2(0, hb, seq=1, sign=(7, 1001)) + v2(30, att, seq=2, sign=(1, 5)),
    "signed_replay.bin": v2(0, hb, sign=(7, 1000)) * 2,
    "unsigned_and_signed.bin": v2(0, hb) + v2(0, hb, seq=1, sign=(0, 77)),
    "bad_incompat.bin": v2(0, hb, incompat=0x02) + v2(0, hb, seq=1),
    "unknown_msgid.bin": v2(0x123456, b"\x01\x02\x03") + v2(0, hb),
    "garbage_false_start.bin": b"\x00\x11\x22" + bytes([0xFD, 20, 0, 0, 9, 1, 1, 0, 0, 0]) + v2(0, hb, seq=3) + b"\x5a" * 20 + v2(0, hb, seq=4),
    "truncated_tail.bin": v2(0, hb) + v2(30, att)[:12],
    "records.tlog": b"".join(struct.pack(">Q", 0x0005FD00FE00FD01 + i) + v2(0, hb, seq=i) for i in range(3)),
}

os.makedirs(HERE, exist_ok=True)
for name, data in seeds.items():
    with open(os.path.join(HERE, name), "wb") as f:
        f.write(data)
print(f"wrote {len(seeds)} seeds to {HERE}")
