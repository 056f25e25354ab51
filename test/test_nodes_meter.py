"""The callback meter of the nodes: what each callback costs, read back from diagnostics."""

import time

from rrr_redundancy.nodes.common import CallbackMeter, parse_callback_cpu


def _busy(seconds):
    end = time.thread_time() + seconds
    while time.thread_time() < end:
        pass


def test_the_meter_adds_each_callbacks_cpu_time_and_reads_back():
    meter = CallbackMeter()
    got = []
    on_msg = meter.wrap('/topic', lambda msg: (got.append(msg), _busy(0.01)))
    on_tick = meter.wrap('on_tick', lambda: _busy(0.002))
    for i in range(3):
        on_msg(i)
    on_tick()
    assert got == [0, 1, 2]
    calls = parse_callback_cpu(meter.summary())
    assert set(calls) == {'/topic', 'on_tick'}
    assert calls['/topic'][0] == 3 and 29.0 <= calls['/topic'][1] <= 40.0
    assert calls['on_tick'][0] == 1 and 1.9 <= calls['on_tick'][1] <= 5.0


def test_a_callback_that_raises_is_counted_and_the_error_goes_on():
    meter = CallbackMeter()

    def fails():
        raise RuntimeError('boom')
    metered = meter.wrap('fails', fails)
    try:
        metered()
    except RuntimeError as exc:
        assert str(exc) == 'boom'
    else:
        raise AssertionError('the error was swallowed')
    assert parse_callback_cpu(meter.summary())['fails'][0] == 1
    assert parse_callback_cpu('') == {}
