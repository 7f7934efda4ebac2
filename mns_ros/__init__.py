"""mns_ros: the robotic mirror-neuron-system model of Rebrova (2013) as a ROS 2 graph.

Sub-packages: ``models`` (pure numpy learning rules), ``sim`` (MuJoCo arm and scene),
``data`` (sequence datasets), ``pipeline`` (offline training and evaluation), ``nodes``
(thin rclpy adapters), ``ros`` (rclpy helpers shared by nodes and the CLI), ``bags``
(rosbag2 record, inspect, play, datasets from bags), ``cli`` (the ``mns`` command).
"""

__version__ = "0.1.0"
