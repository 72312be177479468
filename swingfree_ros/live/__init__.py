"""Driving the live ROS graph from Python (rclpy, but not a node).

``client`` talks to a running graph (move requests, recordings of the topics);
``demo`` and ``record_test_data`` start the graph through
swingfree_ros.process_group and run scripted sessions on it.  The demo, the
benchmarks and the end-to-end tests all use these, so they drive the graph in
one way.
"""
