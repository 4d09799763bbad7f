"""The wire protocol (hal.wire) against the golden vectors the firmware's C end is tested with
(firmware/test/wire_vectors.txt, `make -C firmware test`), and bad bytes never crash it."""
import random
import shutil
import subprocess

import pytest

from hal.errors import FrameError
from hal.wire import (Config, Decoder, Info, Motor, Release, Telemetry, cobs_decode, cobs_encode,
                      crc16_ccitt_false, decode_payload, encode, encode_payload)
from hypothesis import given
from hypothesis import strategies as st
from tests.helpers import FAST, ROOT

VECTORS = ROOT / "firmware" / "test" / "wire_vectors.txt"
TYPES = {"telemetry": Telemetry, "info": Info, "motor": Motor, "config": Config, "release": Release}


def vectors(kind: str) -> list[list[str]]:
    rows = []
    for line in VECTORS.read_text().splitlines():
        parts = line.split()
        if parts and parts[0] == kind:
            rows.append(parts[1:])
    assert rows, kind
    return rows


def unhex(s: str) -> bytes:
    return b"" if s == "-" else bytes.fromhex(s)


@pytest.mark.parametrize("data, crc", vectors("crc"))
def test_crc(data, crc):
    assert crc16_ccitt_false(unhex(data)) == int(crc, 16)


@pytest.mark.parametrize("raw, encoded", vectors("cobs"))
def test_cobs(raw, encoded):
    assert cobs_encode(unhex(raw)) == unhex(encoded)
    assert cobs_decode(unhex(encoded)) == unhex(raw)


def test_cobs_long_blocks_round_trip():
    # Wikipedia's examples 9-11 (longer than any frame of ours), and random data
    assert cobs_encode(bytes(range(1, 256))) == b"\xff" + bytes(range(1, 255)) + b"\x02\xff"
    assert cobs_encode(bytes(range(2, 256)) + b"\x00") == b"\xff" + bytes(range(2, 256)) + b"\x01\x01"
    assert cobs_encode(bytes(range(3, 256)) + b"\x00\x01") == b"\xfe" + bytes(range(3, 256)) + b"\x02\x01"
    rng = random.Random(1)
    for n in (0, 1, 253, 254, 255, 600):
        data = bytes(rng.choice((0, 0, rng.randrange(256))) for _ in range(n))
        enc = cobs_encode(data)
        assert 0 not in enc and cobs_decode(enc) == data


@pytest.mark.parametrize("row", vectors("frame"), ids=lambda r: r[0])
def test_frames_encode_to_the_golden_bytes_and_back(row):
    cls = TYPES[row[0]]
    frame = cls(*(int(v) for v in row[1:-1]))
    wire = unhex(row[-1])
    assert encode(frame) == wire
    assert Decoder(synced=True).feed(wire) == [frame]


@pytest.mark.parametrize("row", vectors("stream"), ids=lambda r: r[-1])
def test_streams_count_good_bad_and_skipped(row):
    data, good, bad, skipped, last = unhex(row[0]), *map(int, row[1:4]), row[4]
    d = Decoder()
    frames = d.feed(data)
    assert (len(frames), d.good, d.bad, d.skipped_bytes) == (good, good, bad, skipped)
    assert (d.last_error.reason if d.last_error else "ok") == last


def test_feeding_byte_by_byte_gives_the_same_frames():
    frames = [Motor(i & 0xFF, (i * 997) % 20001 - 10000, (i * 7) & 0xFF) for i in range(300)]
    wire = b"\x00" + b"".join(encode(f) for f in frames)
    d = Decoder()
    out = [f for b in wire for f in d.feed(bytes([b]))]
    assert out == frames and d.bad == 0


def test_decode_payload_raises_with_the_reason():
    payload = encode_payload(Motor(1, 5, 0))
    with pytest.raises(FrameError) as e:
        decode_payload(payload[:-1] + bytes([payload[-1] ^ 1]))
    assert e.value.reason == "crc"
    with pytest.raises(FrameError) as e:
        decode_payload(b"\x01\x10")
    assert e.value.reason == "short"


def test_random_corruption_never_raises_and_is_counted():
    """Seeded fuzz: flipped, dropped and inserted bytes. Every frame is either decoded intact
    or counted bad; the decoder never raises and always resynchronises."""
    rng = random.Random(5)
    frames = [Telemetry(i & 0xFF, 20 * i, 101325 + i, 2000, 512, -i, 1, 0, i, 0, 100, 0)
              for i in range(2000)]
    out = bytearray(b"\x00")
    damaged = 0
    for f in frames:
        w = bytearray(encode(f))
        if rng.random() < 0.2:
            damaged += 1
            op = rng.randrange(3)
            i = rng.randrange(len(w) - 1)  # keep the delimiter, so damage stays in one frame
            if op == 0:
                w[i] ^= 1 << rng.randrange(8) or 1
                if w[i] == 0:  # a flip to zero splits the frame: two bad pieces
                    w[i] = 0xFF
            elif op == 1:
                del w[i]
            else:
                w.insert(i, rng.randrange(1, 256))
        out += w
    d = Decoder()
    got = []
    for i in range(0, len(out), 7):
        got += d.feed(out[i:i + 7])
    assert set(got) <= set(frames)
    assert d.good == len(got) == len(frames) - d.bad
    assert d.bad == damaged  # CRC-16 catches every one of these
    # and arbitrary garbage
    d = Decoder()
    for _ in range(200):
        d.feed(bytes(rng.randrange(256) for _ in range(rng.randrange(100))))
    assert d.good + d.bad > 0


@pytest.mark.skipif(shutil.which("gcc") is None or shutil.which("make") is None,
                    reason="gcc and make are needed to test the firmware's C framing")
def test_the_firmware_c_framing_agrees_with_the_same_vectors(tmp_path):
    """The firmware's proto.c and ms5837.c, host-compiled, against the same golden file."""
    r = subprocess.run(["make", "-s", "-C", str(ROOT / "firmware"), f"BUILD={tmp_path}", "test"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    assert ", 0 failures" in r.stdout


@FAST
@given(st.lists(st.binary(max_size=64), max_size=20))
def test_any_bytes_on_the_wire_are_counted_never_raised(chunks):
    d = Decoder(synced=True)
    for chunk in chunks:
        for frame in d.feed(chunk):
            assert frame is not None
    assert d.good + d.bad >= 0


@FAST
@given(st.binary(max_size=300))
def test_cobs_round_trips(data):
    assert cobs_decode(cobs_encode(data)) == data


@FAST
@given(st.binary(max_size=40), st.integers(0, 200))
def test_a_good_frame_survives_garbage_around_it(garbage, where):
    frame = encode(Motor(seq=7, duty_bp=-1234, ref_seq=3))
    d = Decoder(synced=False)
    stream = garbage + b"\x00" + frame + garbage[:where] + b"\x00"
    frames = d.feed(stream)
    assert any(isinstance(f, Motor) and f.duty_bp == -1234 for f in frames)
