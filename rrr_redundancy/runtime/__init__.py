"""
Pure logic of the ROS 2 node suite, testable without spinning a node.

The Node classes in :mod:`rrr_redundancy.nodes` are thin adapters (parameters, topics,
services); everything they decide is here: the planner's committed motion and vertex
handshake (:mod:`.planner`), the manager's plan executor and its planning requests
(:mod:`.executor`, :mod:`.planning`), kinematics' gate and its sending to the controller
(:mod:`.trajectory_gate`, :mod:`.sending`), the hardware interface's gate
(:mod:`.hardware_gate`), the JTC's rules (:mod:`.jtc`), the trajectories in effect
(:mod:`.timeline`), watchdogs (:mod:`.watchdog`), the simulated actuators (:mod:`.mock`),
message conversions and their CDR codec (:mod:`.messages`, :mod:`.cdr`) and the run summary
of the main job (:mod:`.summary`).
"""
