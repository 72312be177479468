"""swingfree_ros: swing-free transport of suspended loads with a hydraulic link.

Layout (the math never imports rclpy):
  shaping/      reference profiles, shapers, the method registry and the residual
                definition (paper section 3)
  analysis.py   residual sweeps and band widths
  params.py     the parameter schema (one table per configurable thing)
  rig/          simulated hydraulic axis, pendulum and potentiometers
  control.py    closed-loop position controller (paper Fig. 12)
  simulation.py offline closed loop; metrics.py move metrics from time series
  bags/         rosbag2 recording, repair, reading, comparison
  nodes/        thin rclpy wrappers (shaper, axis sim, controller, recorder)
  cli/          the `swingfree` command
"""
