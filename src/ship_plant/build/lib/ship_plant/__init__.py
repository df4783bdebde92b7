"""6-DOF ship plant: the ROS-free model (kinematics, dynamics, integration) and its node."""
