"""The node's QoS profiles (explicit, as ROS 2 examples do)."""

from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)

__all__ = ["JOINT_STATE_QOS", "LATCHED_QOS", "RELIABLE_QOS"]

#: Reliable, keep last 10: the outputs, /diagnostics and the planned trajectory.
RELIABLE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
#: Latched: reliable, transient local, keep last 1 (a late subscriber gets the last one).
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: Joint states as robot drivers send them: the sensor-data profile (best effort,
#: volatile) with a history of 2000 instead of 5: the depth is local to the reader (it does
#: not affect matching) and holds 4 s of a 500 Hz stream while the executor waits.
JOINT_STATE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=2000,
                             reliability=qos_profile_sensor_data.reliability,
                             durability=qos_profile_sensor_data.durability)
