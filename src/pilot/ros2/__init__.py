"""ROS 2 without a ROS install: flights as ROS 2 bags (:mod:`.bag`, MCAP with the standard
message definitions, :mod:`.messages`). Needs ``pilot-uav[ros2]``."""
