"""The first check of an input message: its size and its rate (runtime.input_guard)."""

import pytest

from rrr_redundancy.runtime.input_guard import InputGuard, WINDOW_S

MS = 1_000_000
WINDOW = int(WINDOW_S * 1e9)


def test_a_message_over_the_size_is_refused_by_its_size():
    g = InputGuard('/task_trajectory', 1000, 50.0)
    assert g.admit(1000, 0) is None
    why = g.admit(10 * 1024 * 1024, 1 * MS)
    assert why == '/task_trajectory: a message of 10485760 bytes, over the 1000 bytes taken'
    assert (g.refused_size, g.refused_rate, g.last_kind) == (1, 0, 'size')
    assert g.summary() == '/task_trajectory=1/0'


def test_the_topics_own_rate_and_its_bursts_pass():
    g = InputGuard('/t', 1000, 50.0)                  # 25 per 0.5 s
    assert all(g.admit(10, i * 20 * MS) is None for i in range(500))   # 50 Hz for 10 s
    g = InputGuard('/t', 1000, 50.0)
    burst = [g.admit(10, 1000 * MS + i * MS) for i in range(20)]      # 20 within 20 ms
    assert burst == [None] * 20                       # (twice a queue of depth 10)


@pytest.mark.parametrize('factor', [10, 100])
def test_nothing_of_a_flood_is_taken_after_its_first_window(factor):
    rate = 50.0
    g = InputGuard('/t', 1000, rate)
    period = int(1e9 / (rate * factor))
    t = [i * period for i in range(int(2e9 / period))]            # 2 s of flood
    out = [g.admit(10, ti) for ti in t]
    first = next(i for i, why in enumerate(out) if why)
    assert first == 25 and t[first] < WINDOW                      # within the first window
    assert out[first].startswith('/t: 26 messages within ')
    assert out[first].endswith(' s, over the 25 per 0.5 s taken (50 a second)')
    assert all(why == out[first] for why in out[first:])          # all refused, one reason
    assert g.refused_rate == len(out) - 25
    assert g.flooding(t[-1] + WINDOW - 1).startswith('still flooded: /t: 26 messages')
    later = t[-1] + WINDOW                                        # a window after it
    assert g.flooding(later) == ''
    assert all(g.admit(10, later + i * 20 * MS) is None for i in range(100))


def test_a_stream_after_a_flood_does_not_prolong_it():
    g = InputGuard('/t', 1000, 50.0)
    for i in range(30):
        g.admit(10, i * MS)                       # 30 within 30 ms: 5 refused
    assert (g.last_kind, g.refused_rate) == ('rate', 5)
    stream = [30 * MS + i * 100 * MS for i in range(1, 20)]       # 10 Hz from then on
    out = [g.admit(10, t) for t in stream]
    refused = [t for t, why in zip(stream, out) if why]        # (the flood's in the window)
    assert refused and max(refused) < 29 * MS + 2 * WINDOW        # gone a window after that
    assert all(why is None for t, why in zip(stream, out) if t >= 29 * MS + 2 * WINDOW)
    assert g.admit(2000, stream[-1] + 1).startswith('/t: a message of 2000 bytes')


def test_a_backlog_released_after_a_stall_is_no_flood():
    """A reliable queue of depth 10 released at once, the stream at 10 Hz going on: taken."""
    g = InputGuard('/t', 1000, 50.0)
    stream = [i * 100 * MS for i in range(20)]                  # 2 s at 10 Hz
    backlog = [stream[-1] + 5000 * MS + i * 10_000 for i in range(10)]   # after 5 s stopped
    after = [backlog[-1] + i * 100 * MS for i in range(1, 20)]
    assert all(g.admit(10, t) is None for t in stream + backlog + after)


def test_a_guard_that_could_admit_nothing_is_refused():
    with pytest.raises(ValueError, match='max_rate_hz must be at least 4'):
        InputGuard('/t', 1000, 2.0)
    with pytest.raises(ValueError, match='max_bytes must be > 0'):
        InputGuard('/t', 0, 50.0)
