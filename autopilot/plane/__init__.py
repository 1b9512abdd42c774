"""The fixed-wing room (ArduPlane's shape over the shared core): roll/pitch/yaw
controllers (APM_Control), TECS (AP_TECS), L1 navigation (AP_L1_Control), and the flight
modes with ArduPlane's numbers.  Never imports :mod:`vehicles` or MAVLink."""
