"""The serial HAL defends itself against a link that misbehaves: duplicated, reordered,
replayed and stale frames, a board clock that jumps, and frames of the host's own types
coming from the board. A scripted port feeds exact byte streams; the clock is simulated.
"""
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hal.link_book import LinkBook, Unwrap
from hal.serial_hal import SerialHal
from hal.serial_params import SerialParams
from hal.types import LinkStatus
from hal.wire import Config, Info, Motor, Release, Status, Telemetry, encode
from profiler.brain.link import LinkLimits, LinkMonitor

OK = int(Status.CONFIGURED)


class ScriptedPort:
    """A port whose received bytes the test writes; no file descriptor, so SerialHal polls."""

    def __init__(self):
        self.rx = bytearray()
        self.tx = bytearray()

    def fileno(self):
        raise AttributeError("no file descriptor")

    @property
    def in_waiting(self):
        return len(self.rx)

    def read(self, n):
        data = bytes(self.rx[:n])
        del self.rx[:n]
        return data

    def write(self, data):
        self.tx += data
        return len(data)

    def close(self):
        pass


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        self.t += 0.004
        return self.t


def tel(seq, t_ms, status=OK, pressure_pa=101325):
    return Telemetry(seq, t_ms, pressure_pa, 2000, 512, 0, status, 0, 0, 0, 0xFFFF, 0)


def opened():
    """A SerialHal past its handshake: telemetry 0 at t = 0 ms, then the INFO confirming it."""
    port, clock = ScriptedPort(), Clock()
    hal = SerialHal("scripted", SerialParams(surface_pressure_pa=101325, connect_timeout_s=1.0,
                                                 max_backlog_frames=1000),
                    open_port=lambda *_: port, clock=clock)
    c = hal._config
    port.rx += encode(tel(0, 0)) + encode(Info(1, 0x0100, c.limit_low_counts, c.limit_high_counts,
                                               c.watchdog_ms, c.failsafe_duty_bp, c.full_travel_ms, 1))
    port.rx[:0] = b"\x00"  # the first delimiter syncs the decoder
    hal.open()
    return hal, port


def feed(hal, port, frames):
    """Write the frames, then read until the HAL has nothing left: the samples it returned."""
    for f in frames:
        port.rx += f if isinstance(f, bytes) else encode(f)
    out = []
    for _ in range(len(frames) + 1):
        s = hal.read()
        if s.missing:
            break
        out.append(s)
    return out


def times(samples):
    return [round(s.t_s, 3) for s in samples]


def test_a_duplicated_frame_is_dropped_and_not_counted_as_lost():
    hal, port = opened()
    got = feed(hal, port, [tel(2, 20), tel(3, 40), tel(3, 40), tel(4, 60)])
    assert times(got) == [0.02, 0.04, 0.06]
    ls = hal.link_status()
    assert ls.frames_lost == 0 and ls.device_resets == 0 and ls.frames_rejected == 1


def test_two_swapped_frames_are_neither_lost_nor_a_restart():
    hal, port = opened()
    got = feed(hal, port, [tel(2, 20), tel(4, 60), tel(3, 40), tel(5, 80)])
    assert times(got) == [0.02, 0.06, 0.08]
    ls = hal.link_status()
    assert ls.frames_lost == 0 and ls.device_resets == 0 and ls.frames_late == 1


def test_a_replayed_old_frame_is_not_a_fresh_sample():
    hal, port = opened()
    frames = [tel(s, 20 * (s - 1)) for s in range(2, 12)]
    got = feed(hal, port, frames + [tel(3, 20, pressure_pa=200000), tel(12, 220)])
    assert times(got)[-1] == 0.22 and len(got) == 11
    assert all(abs(s.depth_m) < 0.01 for s in got)  # the replayed (deep) reading never came out
    ls = hal.link_status()
    assert ls.device_resets == 0 and ls.frames_rejected == 1 and ls.frames_lost == 0


def test_a_stale_frame_whose_sequence_number_wrapped_is_rejected():
    hal, port = opened()
    frames = [tel(s & 0xFF, 20 * (s - 1)) for s in range(2, 300)]
    stale = tel(100, 20 * 99, pressure_pa=200000)  # seq 100 looks 56 ahead of 299 & 0xFF
    got = feed(hal, port, frames + [stale, tel(300 & 0xFF, 20 * 299)])
    assert len(got) == len(frames) + 1 and all(abs(s.depth_m) < 0.01 for s in got)
    assert hal.link_status().frames_rejected == 1 and hal.link_status().device_resets == 0


def test_a_clock_jump_is_a_fault_not_a_sample():
    hal, port = opened()
    got = feed(hal, port, [tel(2, 20), tel(3, 40), tel(4, 40 + 3_000_000), tel(5, 80)])
    assert times(got) == [0.02, 0.04, 0.08]
    assert hal.link_status().clock_jumps == 1
    mon = LinkMonitor(LinkLimits(), 0.02)
    assert mon.check(0.0, LinkStatus(**(_fields(hal.link_status()) | {"clock_jumps": 0}))) is None
    assert "clock jumped" in mon.check(0.02, hal.link_status())


def test_a_clock_that_really_moved_is_followed_after_one_confirming_frame():
    hal, port = opened()
    got = feed(hal, port, [tel(2, 20), tel(3, 5_000_020), tel(4, 5_000_040), tel(5, 5_000_060)])
    assert times(got) == [0.02, 0.06, 0.08]  # time goes on from where it was
    assert hal.link_status().clock_jumps == 1


@pytest.mark.parametrize("frame", [Release(7), Motor(7, 10000, 0), Config(7, 0, 1023, 500, 10000, 12000)])
def test_frames_of_the_hosts_own_types_from_the_board_are_counted_and_dropped(frame):
    hal, port = opened()
    got = feed(hal, port, [tel(2, 20), frame, tel(3, 40)])
    assert times(got) == [0.02, 0.04]
    ls = hal.link_status()
    assert ls.frames_rejected == 1 and ls.frames_lost == 0


def test_a_restarted_firmware_is_still_a_restart():
    hal, port = opened()
    got = feed(hal, port, [tel(2, 20), tel(3, 40), tel(0, 0, status=0), tel(1, 20, status=0)])
    assert times(got) == [0.02, 0.04, 0.06, 0.08]
    assert hal.link_status().device_resets == 1 and hal.link_status().frames_lost == 0


def _fields(ls):
    return {k: getattr(ls, k) for k in ls.__dataclass_fields__}


# -- the byte stream and frame sequences, adversarially ---------------------------------------

_frame = st.one_of(
    st.builds(tel, st.integers(0, 255), st.integers(0, 2**32 - 1), st.integers(0, 0xFFFF),
              st.integers(-(2**31), 2**31 - 1)),
    st.builds(Info, st.integers(0, 255), st.integers(0, 0xFFFF), st.integers(0, 0xFFFF),
              st.integers(0, 0xFFFF), st.integers(0, 0xFFFF), st.integers(-(2**15), 2**15 - 1),
              st.integers(0, 0xFFFF), st.integers(0, 255)),
    st.builds(Release, st.integers(0, 255), st.integers(0, 255)),
    st.builds(Motor, st.integers(0, 255), st.integers(-(2**15), 2**15 - 1), st.integers(0, 255)),
)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.one_of(_frame, st.binary(max_size=80)), max_size=40))
def test_no_byte_stream_or_frame_sequence_breaks_the_hal(items):
    hal, port = opened()
    got = feed(hal, port, items)
    ts = [s.t_s for s in got]
    assert ts == sorted(ts) and len(set(ts)) == len(ts)  # time only goes forward
    ls = hal.link_status()
    assert ls.frames_lost <= 255 * len(items)


@settings(max_examples=60, deadline=None)
@given(st.permutations(list(range(2, 12))), st.lists(st.integers(2, 11), max_size=4))
def test_reordered_and_duplicated_sequences_never_count_as_lost_or_restart(order, dups):
    hal, port = opened()
    frames = [tel(s, 20 * (s - 1)) for s in order] + [tel(s, 20 * (s - 1)) for s in dups]
    feed(hal, port, frames)
    ls = hal.link_status()
    assert ls.device_resets == 0 and ls.clock_jumps == 0
    assert ls.frames_lost == 0 and ls.frames_rejected == len(dups)


# -- the bookkeeping alone (hal.link_book), frames and host times in, decisions out -------------

def _book() -> LinkBook:
    return LinkBook(period_s=0.02, clock_slack_s=0.05, max_clock_rate=1.1)


def _frame(seq: int, t_ms: int, configured: bool = True) -> Telemetry:
    return Telemetry(seq, t_ms, 101325, 2000, 512, 0, Status.CONFIGURED if configured else 0, 0, 0, 0, 0xFFFF, 0)


def test_the_book_takes_new_samples_drops_duplicates_and_counts_gaps():
    book = _book()
    assert book.admit_telemetry(_frame(1, 1000), 0.0, None) == 1.0
    assert book.admit_telemetry(_frame(1, 1000), 0.001, 1.0) is None and book.rejected == 1
    assert book.admit_telemetry(_frame(4, 1060), 0.06, 1.0) == pytest.approx(1.06)
    assert book.lost == 2  # 2 and 3 never came
    assert book.admit_telemetry(_frame(3, 1040), 0.061, 1.06) is None  # late: fills its gap
    assert (book.lost, book.late) == (1, 1)
    assert book.admit_telemetry(_frame(3, 1040), 0.062, 1.06) is None and book.rejected == 2  # now stale


def test_a_clock_jump_is_followed_once_the_next_frame_confirms_it():
    book = _book()
    book.admit_telemetry(_frame(1, 1000), 0.0, None)
    assert book.admit_telemetry(_frame(2, 9000), 0.02, 1.0) is None and book.clock_jumps == 1
    t_s = book.admit_telemetry(_frame(3, 9020), 0.04, 1.0)
    assert t_s == pytest.approx(1.04)  # time goes on continuously across the jump


def test_a_restarted_board_continues_one_period_after_the_last_sample():
    book = _book()
    book.admit_telemetry(_frame(10, 50_000), 0.0, None)
    assert book.admit_telemetry(_frame(0, 10, configured=False), 0.02, 50.0) == pytest.approx(50.02)
    assert book.resets == 1


def test_info_frames_are_admitted_by_their_sequence_number():
    book = _book()
    assert book.admit_seq(200) and not book.admit_seq(200) and book.admit_seq(202)
    assert book.lost == 1 and book.admit_seq(201) and book.lost == 0
    assert not book.admit_seq(150) and book.rejected == 2


def test_unwrap_totals_a_wrapping_counter_and_restarts_with_the_device():
    u = Unwrap(8)
    for value in (250, 255, 3, 10):
        u.update(value)
    assert u.total == 16
    u.update(2)  # a big jump backwards: the device restarted, counting from 2
    assert u.total == 18
