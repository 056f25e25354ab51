"""
Pure logic of the ROS 2 node suite, testable without spinning a node.

The Node classes in :mod:`rrr_redundancy.nodes` are thin adapters (parameters, topics,
services); everything they decide is here: the planner's motion clock and vertex handshake
(:mod:`.planner`), the manager's plan executor (:mod:`.executor`), the safety gates and
watchdogs (:mod:`.gates`), the simulated actuators (:mod:`.mock`), message conversions
(:mod:`.messages`) and the run summary of the main job (:mod:`.summary`).
"""
