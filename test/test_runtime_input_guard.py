"""The first check of an input message: its size and its rate (runtime.input_guard)."""

import pytest

from rrr_redundancy.runtime.input_guard import InputGuard, WINDOW_S

MS = 1_000_000


def test_a_message_over_the_size_is_refused_by_its_size():
    g = InputGuard('/task_trajectory', 1000, 50.0)
    assert g.admit(1000, 0) is None
    why = g.admit(10 * 1024 * 1024, 1 * MS)
    assert why == '/task_trajectory: a message of 10485760 bytes, over the 1000 bytes taken'
    assert (g.refused_size, g.refused_rate) == (1, 0)


def test_the_topics_own_rate_and_its_bursts_pass():
    g = InputGuard('/t', 1000, 50.0)                  # 25 per 0.5 s
    assert all(g.admit(10, i * 20 * MS) is None for i in range(500))   # 50 Hz for 10 s
    g = InputGuard('/t', 1000, 50.0)
    burst = [g.admit(10, 1000 * MS + i * MS) for i in range(20)]      # 20 within 20 ms
    assert burst == [None] * 20                       # (twice a queue of depth 10)


@pytest.mark.parametrize('factor', [10, 100])
def test_a_flood_is_refused_within_a_window_and_the_rate_passes_after_it(factor):
    rate = 50.0
    g = InputGuard('/t', 1000, rate)
    period = int(1e9 / (rate * factor))
    t = [i * period for i in range(int(2e9 / period))]            # 2 s of flood
    out = [g.admit(10, ti) for ti in t]
    first = next(i for i, why in enumerate(out) if why)
    assert t[first] < WINDOW_S * 1e9                              # within the first window
    assert '/t: 26 messages within' in out[first] and 'over the 50 per second' in out[first]
    admitted = sum(why is None for why in out)
    assert admitted <= rate * 2.0 + rate * WINDOW_S               # the limit, not the flood
    assert g.refused_rate == len(out) - admitted
    later = t[-1] + int(WINDOW_S * 1e9)
    assert all(g.admit(10, later + i * 20 * MS) is None for i in range(100))


def test_a_guard_that_could_admit_nothing_is_refused():
    with pytest.raises(ValueError, match='max_rate_hz must be at least 2'):
        InputGuard('/t', 1000, 1.0)
    with pytest.raises(ValueError, match='max_bytes must be > 0'):
        InputGuard('/t', 0, 50.0)


def test_a_flood_is_reported_until_a_window_passes_without_excess():
    g = InputGuard('/t', 1000, 50.0)
    for i in range(30):
        g.admit(10, i * MS)                       # 30 within 30 ms: 5 refused
    assert g.last_kind == 'rate' and g.refused_rate == 5
    assert g.flooding(29 * MS + int(WINDOW_S * 1e9) - 1).startswith('still flooded: /t: 26 ')
    assert g.flooding(29 * MS + int(WINDOW_S * 1e9)) == ''
    g.admit(2000, 300 * MS)
    assert g.last_kind == 'size'


def test_a_backlog_released_after_a_stall_is_no_flood():
    """A reliable queue of depth 10 released at once, the stream at 10 Hz going on: taken."""
    g = InputGuard('/t', 1000, 50.0)
    stream = [i * 100 * MS for i in range(20)]                  # 2 s at 10 Hz
    backlog = [stream[-1] + 5000 * MS + i * 10_000 for i in range(10)]   # after 5 s stopped
    after = [backlog[-1] + i * 100 * MS for i in range(1, 20)]
    assert all(g.admit(10, t) is None for t in stream + backlog + after)
