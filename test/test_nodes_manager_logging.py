"""The manager's answers to ~/reset, refused then accepted, are logged without an exception."""

from types import SimpleNamespace

import rclpy.logging

from rrr_redundancy.nodes.redundancy_manager import RedundancyManager


def test_a_refused_then_accepted_reset_is_logged_and_answered():
    # rclpy's logger keeps the severity of each call site and raises ValueError when one
    # logs at another: a manager that logged both answers from one line exited at the
    # first accepted reset after a refused one (fresh-clone CI, test_manager_restarted_mid_run)
    answers = iter([(False, 'cannot reset: no /joint_states yet'), (True, 'resumed')])
    logger = rclpy.logging.get_logger('reset_logging_test')     # one, as a node's
    fake = SimpleNamespace(ex=SimpleNamespace(reset=lambda now: next(answers)),
                           now_ns=lambda: 0, after_event=lambda: None,
                           get_logger=lambda: logger, steady_ns=lambda: 0,
                           ee_guard=SimpleNamespace(flooding=lambda now: ''))
    for success in (False, True):
        res = RedundancyManager.on_reset(fake, None, SimpleNamespace(success=None,
                                                                     message=''))
        assert res.success is success
