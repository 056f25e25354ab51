"""The manager's 10 Hz tick (``on_timer``): its watchdogs run at every tick but a late one."""

from types import SimpleNamespace

from rrr_redundancy.nodes.redundancy_manager import RedundancyManager, TIMER_PERIOD_NS

MS = 1_000_000


def test_the_watchdogs_run_at_every_tick_of_the_period_and_skip_a_late_one():
    # a timer keeps its phase: the gaps between ticks fall either side of the period; after
    # a stall (a long callback) one tick comes late, and what queued is taken first
    checked = []
    clock = iter([0, 101 * MS, 199 * MS, 305 * MS, 700 * MS, 799 * MS])
    fake = SimpleNamespace(
        last_timer_ns=None, now_ns=lambda: next(clock), after_event=lambda: None,
        ex=SimpleNamespace(check_watchdogs=checked.append, linked=True, phase='moving',
                           state='moving 1'),
        state_pub=SimpleNamespace(publish=lambda msg: None))
    for _ in range(6):
        RedundancyManager.on_timer(fake)
    assert TIMER_PERIOD_NS == 100 * MS
    assert checked == [101 * MS, 199 * MS, 305 * MS, 799 * MS]     # not 0, not 700 (late)
