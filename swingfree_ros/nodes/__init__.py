"""Thin rclpy wrappers over the ROS-free modules; each node module has ``main()``.

Run one as a console script (``ros2 run swingfree_ros <node>``) or with
``python -m swingfree_ros.nodes.<node> --ros-args ...`` (what the bring-up does).
"""
