# pilot ros2 --config configs/ros2.yaml: every key is optional (these are the defaults).
# See docs/deployment.md ("ROS 2") for the wiring to a RealSense, an odometry source and PX4.
model: null            # an ONNX student; null: the shipped `planner` for `platform`
planner: pilot
platform: quadrotor
limits: false          # true: also project each plan into the limits, as the simulated
                       # student does by default (~0.6 ms more a frame)
# domain_id: 0         # default: the ROS_DOMAIN_ID environment variable, else 0
topics:
  depth: /camera/depth/image_rect_raw        # sensor_msgs/Image, 16UC1 mm or 32FC1 m
  odometry: /odom                            # nav_msgs/Odometry (pose in map, twist in base_link)
  goal: /goal_pose                           # geometry_msgs/PoseStamped (in map)
  trajectory: /pilot/trajectory              # nav_msgs/Path, every 0.1 s over the horizon
  control_points: /pilot/control_points      # nav_msgs/Path, the Bézier control points
  setpoint: /fmu/in/trajectory_setpoint      # px4_msgs/TrajectorySetpoint (NED)
  offboard_mode: /fmu/in/offboard_control_mode  # px4_msgs/OffboardControlMode heartbeat
  px4_odometry: /fmu/out/vehicle_odometry    # px4_msgs/VehicleOdometry (odometry_source: px4)
sensor_reliability: best_effort  # depth, odometry and setpoint QoS (ROS 2's sensor data)
sensor_depth: 1
ros_distro: humble       # the ros_discovery_info layout: humble (24-byte Gids) or jazzy (16)
odometry_source: odometry  # or px4: VehicleOdometry on topics.px4_odometry
map_frame: map            # the odometry's pose and the goal (odom: an odometry without a map)
base_frame: base_link     # the odometry's twist (child_frame_id)
camera_frame: camera_depth_optical_frame  # the depth image; inputs in another frame: hold
camera_rotation_xyzw: [-0.5, 0.5, -0.5, 0.5]  # the optical frame in base_link (the model's)
odometry_timeout_s: 0.2   # older odometry at a frame's stamp: hold
depth_scale_16uc1: 0.001  # metres per 16UC1 unit (RealSense: millimetres)
setpoint_lookahead_s: 0.1
planning_period_s: 0.1    # plan at the model's 10 Hz; frames in between are dropped
