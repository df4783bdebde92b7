"""Sensors (GNSS, IMU, compass) of the ship and the estimator over them."""
