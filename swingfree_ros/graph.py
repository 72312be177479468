"""Names and message types of the ROS graph (docs/architecture.md), ROS-free.

One definition for the nodes, the recorder, the bag reader, the client and the
benchmarks: a topic renamed here is renamed everywhere.
"""
TOPIC_SETPOINT = '/shaper/setpoint'
TOPIC_PLAN = '/shaper/plan'
TOPIC_MOVE = '/shaper/move'
TOPIC_JOINT_STATES = '/axis/joint_states'
TOPIC_TRUE_STATE = '/axis/true_state'
TOPIC_COMMANDS = '/controller/commands'
TOPIC_DIAGNOSTICS = '/diagnostics'
SERVICE_START_MOVE = '/shaper/start_move'
SERVICE_STOP = '/shaper/stop'
SERVICE_IDENTIFY = '/shaper/identify'
SERVICE_ENABLE = '/controller/enable'
JOINT_NAMES = ['link', 'swing']
SETPOINT_JOINT = 'link'

#: The graph's topics with their message types: what the recorder records by default
#: and what the bag reader expects to find.
TOPIC_TYPES = {
    TOPIC_SETPOINT: 'trajectory_msgs/msg/JointTrajectory',
    TOPIC_PLAN: 'trajectory_msgs/msg/JointTrajectory',
    TOPIC_MOVE: 'std_msgs/msg/String',
    TOPIC_JOINT_STATES: 'sensor_msgs/msg/JointState',
    TOPIC_TRUE_STATE: 'sensor_msgs/msg/JointState',
    TOPIC_COMMANDS: 'std_msgs/msg/Float64MultiArray',
    TOPIC_DIAGNOSTICS: 'diagnostic_msgs/msg/DiagnosticArray',
}
