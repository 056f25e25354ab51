"""
The whole suite against the shapes of a real joint_state_broadcaster and JTC, as processes.

The mock driver in its broadcaster mode: the bed's joint names (not the suite's), published
in the broadcaster's own order with two passive joints the suite does not use, NaN
velocities (the hardware exports none) and NaN efforts, at 50 Hz. Its JTC takes the bed's
names, fed by hardware_interface in the JTC's own joint order. Manager and kinematics read
/joint_states by ``joint_names``; the manager derives delta's velocity from the positions
for its settle check (a NaN is never trusted, so with NaN taken at its word no vertex would
settle). Every strategy's handshake needs that settling: a run completes. The visualizer
(the bed's own drawing, remapped under /bed) computes the measured pose from those
messages, by the bed's names, with the same code as the mock from its own positions: the
two agree stamp by stamp (a check of the map and of the stream, not of the kinematics).
"""

import math

from conftest import close_session, make_session, mock_params
import pytest

DURATION = 0.6
BED = ['arm_a', 'arm_b', 'arm_c', 'carriage']          # theta_1, theta_2, theta_3, delta
SHOWN = ['passive_1', 'carriage', 'arm_c', 'passive_2', 'arm_a', 'arm_b']
CONTROLLER = ['carriage', 'arm_a', 'arm_b', 'arm_c']     # the JTC's joints, in its order
SOURCES = ['delta', 'theta_1', 'theta_2', 'theta_3']     # ... and the suite's name of each


@pytest.fixture(scope='module')
def suite(ros_context, process_group):
    """Start the six nodes in the broadcaster's shapes; yield (session, poses, markers)."""
    from geometry_msgs.msg import PoseStamped
    from visualization_msgs.msg import MarkerArray

    from rrr_redundancy.nodes.common import STREAM_QOS
    from rrr_redundancy.runtime.messages import planar, to_ns

    from rrr_redundancy.config import config_file
    from rrr_redundancy.trajectories import load_trajectories
    traj = load_trajectories(config_file('trajectories.yaml'), phi=0.0,
                             duration=DURATION)['t_I']
    g = process_group
    g.start('mock_driver', mock_params(traj, joint_names=BED, broadcast_joints=SHOWN,
                                       velocity_interface=False, joint_states_rate_hz=50.0),
            extra=())                          # on the JTC's topic, fed by the interface
    # (every per-joint parameter of the hardware interface in the JTC's order)
    tau = 2 * math.pi
    g.start('hardware_interface', {
        'joints': CONTROLLER, 'trajectory_names': SOURCES, 'state_timeout': 0.5,
        'lower': [-0.5, -tau, -tau, -tau], 'upper': [0.5, tau, tau, tau],
        'v_max': [3.0, 20.0, 20.0, 20.0], 'max_start_error': [0.002, 0.02, 0.02, 0.02]})
    g.start('kinematics', {'joint_names': BED})
    g.start('redundancy_manager', {'strategy': 'discrete', 'joint_names': BED})
    g.start('trajectory_planner', {'duration': DURATION})
    v0 = traj.vertices[0]
    g.start('visualizer', {'joint_names': BED, 'initial_pose': [float(v0[0]), float(v0[1]),
                                                                0.0]},
            extra=('-r', '/ee_pose_measured:=/bed/ee_pose_measured',
                   '-r', '/mechanism_markers:=/bed/mechanism_markers'))
    session = make_session(ros_context, process_group, record_measured=False)
    poses = {'mock': {}, 'bed': {}}
    markers = []
    for key, topic in (('mock', '/ee_pose_measured'), ('bed', '/bed/ee_pose_measured')):
        session.mon.create_subscription(
            PoseStamped, topic, lambda m, k=key: poses[k].__setitem__(
                to_ns(m.header.stamp), planar(m.pose)), STREAM_QOS)
    session.mon.create_subscription(MarkerArray, '/bed/mechanism_markers', markers.append, 1)
    try:
        assert session.lifecycle('hardware_interface', 'configure', timeout=30.0)
        # active once its /joint_states are fresh and the mock's JTC subscribes
        session.spin_until(lambda: session.lifecycle('hardware_interface', 'activate'), 30.0,
                           'hardware_interface active')
        session.wait_ready(timeout=30.0)
        session.spin_until(lambda: all(session.diagnostics(n) for n in (
            'kinematics', 'hardware_interface', 'mock_driver')), 5.0, 'the diagnostics')
        yield session, poses, markers
    finally:
        close_session(session)


@pytest.mark.parametrize('strategy', ['discrete', 'continuous'])
def test_a_run_completes_on_the_broadcasters_shapes(suite, strategy):
    session, poses, _ = suite
    res = session.set_parameters('redundancy_manager', {'strategy': strategy})
    assert res == [(True, '')], res
    session.spin_until(lambda: f'strategy={strategy}' in (session.mon.manager_state or ''),
                       10.0, 'the strategy')
    nodes = ('kinematics', 'hardware_interface', 'mock_driver')
    before = {n: dict(session.diagnostics(n)) for n in nodes}
    rec = session.run(timeout=40.0)
    states = [s.split(' strategy=')[0] for _, s in rec.manager_states]
    assert 'done' in [s for _, s in rec.planner_states], states
    assert not any(s.startswith('fault') for s in states), states
    assert {'settling 0', 'moving 1', 'moving 2'} <= set(states), states   # (settled at 0)
    session.spin_for(1.1)
    after = {n: session.diagnostics(n) for n in before}
    assert after['kinematics']['refused'] == before['kinematics']['refused'], \
        after['kinematics'].get('last_refusal')
    assert after['hardware_interface']['refused'] == before['hardware_interface']['refused'], \
        after['hardware_interface'].get('last_refusal')
    assert after['mock_driver']['trajectories_rejected'] == '0', \
        after['mock_driver'].get('last_rejection')
    assert after['mock_driver']['limit_events'] == '0'
    # the bed's visualizer: the mock's measured pose, from the broadcaster's messages
    # (once the mock's estimate has moved: before, it is its initial pose itself, not the
    # forward kinematics of its quantized positions)
    initial = poses['mock'][min(poses['mock'])]
    both = sorted(t for t in set(poses['mock']) & set(poses['bed'])
                  if t > rec.planner_states[0][0] and poses['mock'][t] != initial)
    assert len(both) >= 50, (len(poses['mock']), len(poses['bed']))
    err = max(max(abs(a - b) for a, b in zip(poses['mock'][t], poses['bed'][t]))
              for t in both)
    assert err <= 1e-9, err


def test_the_visualizer_draws_the_bed(suite):
    session, _, markers = suite
    session.spin_until(lambda: markers, 5.0, '/bed/mechanism_markers')
    names = [m.ns for m in markers[-1].markers]
    assert names == ['links', 'platform', 'rail', 'carriage'], names
    assert all(m.header.frame_id == 'base' for m in markers[-1].markers)


#: entries of the table a node creates only in another configuration
OPTIONAL = {('hardware_interface', 'publishes'): {'/forward_position_controller/commands'}}
#: the visualizer's names in this test, and the table's
REMAPPED = {'/bed/ee_pose_measured': '/ee_pose_measured',
            '/bed/mechanism_markers': '/mechanism_markers'}


@pytest.mark.parametrize('node', ['trajectory_planner', 'redundancy_manager', 'kinematics',
                                  'hardware_interface', 'mock_driver', 'visualizer'])
def test_every_endpoint_of_the_node_is_in_the_interface_table(suite, node):
    # the SROS2 policy is generated from the table: an endpoint missing from it would be
    # denied on the bed, one the node lacks would be allowed for nothing
    from rrr_redundancy.security import NODES, RCLPY
    session = suite[0]
    mon = session.mon
    session.spin_until(lambda: node in mon.get_node_names(), 10.0, f'{node} in the graph')
    graph = {'publishes': mon.get_publisher_names_and_types_by_node,
             'subscribes': mon.get_subscriber_names_and_types_by_node,
             'serves': mon.get_service_names_and_types_by_node,
             'calls': mon.get_client_names_and_types_by_node}
    for field, query in graph.items():
        got = {REMAPPED.get(name, name) for name, _ in query(node, '/')}
        want = {n.replace('~', f'/{node}') for n in getattr(NODES[node], field)}
        rclpy_own = {n.replace('~', f'/{node}') for n in getattr(RCLPY, field)}
        assert got <= want | rclpy_own, (field, sorted(got - want - rclpy_own))
        assert want - got <= OPTIONAL.get((node, field), set()), (field, sorted(want - got))
