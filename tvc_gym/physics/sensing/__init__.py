"""Sensing: IMU, magnetometer, barometer, pitot models and the attitude estimator (AHRS)."""
