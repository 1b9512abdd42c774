"""The navigation filter: an error-state extended Kalman filter in the shape of
ArduPilot's EKF3 (and PX4's EKF2), compiled with numba.

* ``layout``: the filter's workspace, one numba record (states, covariance, buffers,
  health), and the error-state indices;
* ``quat``: the quaternion and rotation arithmetic the kernels share;
* ``predict``: IMU down-sampling to the filter rate, strapdown state prediction and the
  covariance prediction on the delayed time horizon;
* ``fusion``: the sequential scalar update with innovation gating and the error-state
  injection; GPS position/velocity and barometric height models;
* ``mag``: 3-axis magnetometer, heading and declination fusion;
* ``airdata``: true airspeed, synthetic sideslip and multirotor drag fusion (wind);
* ``output``: the output predictor that brings the delayed solution to the present;
* ``filter``: the per-IMU-sample entry point (alignment, aiding, timeouts, resets,
  health flags);
* ``status``: the Python side -- STATUSTEXTs at the moments ArduPilot sends them, the
  EKF_STATUS_REPORT numbers and flags, the GPS quality checks.
"""
