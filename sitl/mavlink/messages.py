"""Telemetry message builders: each reads the vehicle state and returns packed bytes.

Values are what ArduCopter reports: the autopilot's *estimate* for attitude and
position, the GPS receiver's last fix for GPS_RAW_INT, raw sensor samples for the IMU
and barometer messages, and the simulator's truth only in SIMSTATE and
HIL_STATE_QUATERNION (ArduPilot SITL's ground-truth messages).
"""
from __future__ import annotations

import math
import time

import numpy as np

from autopilot import Mode
from autopilot.copter.arming import prearm_failures
from autopilot.layout import (M_IMU, S_EUL_TGT, S_GYROF, S_POS_TGT, S_THR_OUT, S_VEL_TGT)
from sitl.mavlink.codec import mavlink
from sitl.mavlink.devices import gimbal_device_attitude_status
from sitl.mavlink.state import VehicleLink, clamp_int, deg_e7

M = mavlink
GUIDED_FLAG_MODES = {Mode.AUTO, Mode.GUIDED, Mode.LOITER, Mode.RTL, Mode.BRAKE}
SENSORS_PRESENT = (M.MAV_SYS_STATUS_SENSOR_3D_GYRO | M.MAV_SYS_STATUS_SENSOR_3D_ACCEL
                   | M.MAV_SYS_STATUS_SENSOR_3D_MAG | M.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
                   | M.MAV_SYS_STATUS_SENSOR_GPS | M.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
                   | M.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION | M.MAV_SYS_STATUS_SENSOR_YAW_POSITION
                   | M.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL | M.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
                   | M.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS | M.MAV_SYS_STATUS_SENSOR_RC_RECEIVER
                   | M.MAV_SYS_STATUS_AHRS | M.MAV_SYS_STATUS_SENSOR_BATTERY
                   | M.MAV_SYS_STATUS_PREARM_CHECK)
T_TO_MGAUSS = 1e7
G0 = 9.80665
CELL_MV_MAX, NO_CELL, NO_TEMPERATURE = 65534, 65535, 32767          # BATTERY_STATUS "unknown" values
CHARGE_STATES = (M.MAV_BATTERY_CHARGE_STATE_OK, M.MAV_BATTERY_CHARGE_STATE_LOW,
                 M.MAV_BATTERY_CHARGE_STATE_CRITICAL)                 # by failsafe stage


def base_mode(link: VehicleLink) -> int:
    """ArduCopter's base_mode: custom mode, stabilize and manual input always; guided for
    the autonomous modes; safety-armed when armed."""
    ap = link.ap
    flags = (M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | M.MAV_MODE_FLAG_STABILIZE_ENABLED
             | M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED)
    if ap.mode in GUIDED_FLAG_MODES:
        flags |= M.MAV_MODE_FLAG_GUIDED_ENABLED
    if ap.armed:
        flags |= M.MAV_MODE_FLAG_SAFETY_ARMED
    return flags


def system_status(link: VehicleLink) -> int:
    ap = link.ap
    if not ap.attitude_ok:
        return M.MAV_STATE_BOOT
    fs = ap.failsafe
    if fs.battery_stage or fs.gcs_active or fs.rc_active or fs.ekf_active:   # any_failsafe_triggered
        return M.MAV_STATE_CRITICAL
    return M.MAV_STATE_ACTIVE if ap.armed and not ap.landed else M.MAV_STATE_STANDBY


def heartbeat(link: VehicleLink) -> bytes:
    return link.encoder.heartbeat(link.mav_type, M.MAV_AUTOPILOT_ARDUPILOTMEGA, base_mode(link),
                                  int(link.ap.mode), system_status(link), 3)


def sensors_enabled(link: VehicleLink, present: int) -> int:
    """GCS_MAVLINK::update_sensor_status_flags: the AHRS counts as enabled once it is
    initialised (EKF3: 20 s after boot)."""
    return present if link.ap.ahrs_initialised else present & ~M.MAV_SYS_STATUS_AHRS


def navigation_health(link: VehicleLink, healthy: int) -> int:
    """``healthy`` less the AHRS, gyro/accelerometer and GPS bits that are not healthy."""
    ap = link.ap
    if not ap.ahrs_healthy:
        healthy &= ~M.MAV_SYS_STATUS_AHRS
    if not ap.attitude_ok:
        healthy &= ~(M.MAV_SYS_STATUS_SENSOR_3D_GYRO | M.MAV_SYS_STATUS_SENSOR_3D_ACCEL)
    if ap.gps is None or ap.gps.fix_type < 3:
        healthy &= ~M.MAV_SYS_STATUS_SENSOR_GPS
    return healthy


def failsafe_health(link: VehicleLink, healthy: int) -> int:
    """``healthy`` less the battery bit after a battery failsafe, the RC receiver's without
    RC (or in its failsafe), and the geofence's while a fence is breached."""
    ap = link.ap
    if ap.failsafe.battery_stage:
        healthy &= ~M.MAV_SYS_STATUS_SENSOR_BATTERY
    if not ap.failsafe.rc_ok():
        healthy &= ~M.MAV_SYS_STATUS_SENSOR_RC_RECEIVER
    # ArduPilot sets the geofence health bit whenever the fence has not failed, enabled or
    # not (GCS_MAVLINK::update_sensor_status_flags); MAVProxy announces "fence breach" on a
    # cleared bit, so a disabled fence must still read healthy
    healthy |= M.MAV_SYS_STATUS_GEOFENCE
    if ap.params["FENCE_ENABLE"] and ap.failsafe.fence_breach():
        healthy &= ~M.MAV_SYS_STATUS_GEOFENCE
    return healthy


def sensor_health(link: VehicleLink) -> int:
    ap = link.ap
    healthy = failsafe_health(link, navigation_health(link, SENSORS_PRESENT))
    if prearm_failures(ap) and not ap.armed:
        healthy &= ~M.MAV_SYS_STATUS_PREARM_CHECK
    return healthy


def battery_remaining_pct(link: VehicleLink) -> int:
    ap = link.ap
    cap = ap.params["BATT_CAPACITY"]
    if cap <= 0:
        return -1
    return clamp_int(100.0 * (1.0 - ap.battery.consumed_mah / cap), 0, 100)


def sys_status(link: VehicleLink) -> bytes:
    ap = link.ap
    present = SENSORS_PRESENT | (M.MAV_SYS_STATUS_GEOFENCE if ap.params["FENCE_ENABLE"] else 0)
    return sys_status_of(link, present, sensor_health(link))


def sys_status_of(link: VehicleLink, present: int, health: int) -> bytes:
    """SYS_STATUS with these sensors present and healthy, the battery's state."""
    b = link.ap.battery
    enabled = sensors_enabled(link, present)
    return link.encoder.sys_status(present, enabled, health, 150,
                                   clamp_int(b.voltage_v * 1000, 0, 65535),
                                   clamp_int(b.current_a * 100, -1, 32767),
                                   battery_remaining_pct(link), 0, 0, 0, 0, 0, 0,
                                   present, enabled, health)


def attitude(link: VehicleLink) -> bytes:
    ap = link.ap
    roll, pitch, yaw = ap.euler
    r = ap.st[S_GYROF:S_GYROF + 3]
    return link.encoder.attitude(link.time_boot_ms, roll, pitch, yaw, r[0], r[1], r[2])


def attitude_quaternion(link: VehicleLink) -> bytes:
    ap = link.ap
    q = ap.quaternion
    r = ap.st[S_GYROF:S_GYROF + 3]
    return link.encoder.attitude_quaternion(link.time_boot_ms, q[0], q[1], q[2], q[3], r[0], r[1], r[2],
                                            [0.0, 0.0, 0.0, 0.0])


def _heading_cdeg(yaw: float) -> int:
    return int(round(math.degrees(yaw) % 360.0 * 100)) % 36000


def global_position_int(link: VehicleLink) -> bytes:
    ap = link.ap
    loc = ap.location
    v = ap.velocity_ned
    if loc is None:
        return link.encoder.global_position_int(link.time_boot_ms, 0, 0, 0, 0, 0, 0, 0, 65535)
    return link.encoder.global_position_int(
        link.time_boot_ms, deg_e7(loc.lat_deg), deg_e7(loc.lon_deg), clamp_int(loc.alt_m * 1000, -2**31, 2**31 - 1),
        clamp_int(ap.altitude_above_home_m * 1000, -2**31, 2**31 - 1),
        clamp_int(v[0] * 100, -32768, 32767), clamp_int(v[1] * 100, -32768, 32767),
        clamp_int(v[2] * 100, -32768, 32767), _heading_cdeg(ap.euler[2]))


def local_position_ned(link: VehicleLink) -> bytes | None:
    """Only with a position relative to the EKF origin (GCS_MAVLINK::send_local_position:
    none before the filter aids from its origin -- MAVSDK takes any LOCAL_POSITION_NED for
    "local position ok")."""
    ap = link.ap
    if not ap.relative_position_ok:
        return None
    p, v = ap.position_ned, ap.velocity_ned
    return link.encoder.local_position_ned(link.time_boot_ms, p[0], p[1], p[2], v[0], v[1], v[2])


def gps_raw_int(link: VehicleLink) -> bytes:
    fix = link.ap.gps
    t_us = link.time_us
    if fix is None or fix.fix_type < 2:
        return link.encoder.gps_raw_int(t_us, 1 if fix is not None else 0, 0, 0, 0, 65535, 65535, 65535,
                                        65535, 0, 0, 0, 0, 0, 0)
    vn, ve, vd = fix.vel_ned_m_s
    gs = math.hypot(vn, ve)
    cog = int(round(math.degrees(math.atan2(ve, vn)) % 360 * 100)) % 36000
    hacc = clamp_int(fix.h_acc_m * 1000, 0, 2**32 - 1)
    return link.encoder.gps_raw_int(t_us, fix.fix_type, deg_e7(fix.lat_deg), deg_e7(fix.lon_deg),
                                    clamp_int(fix.alt_m * 1000, -2**31, 2**31 - 1), 70, 110,
                                    clamp_int(gs * 100, 0, 65535), cog, fix.satellites,
                                    clamp_int(fix.alt_m * 1000, -2**31, 2**31 - 1), hacc, 2 * hacc, 100, 0)


def vfr_hud(link: VehicleLink) -> bytes:
    ap = link.ap
    sim = link.sim
    v = ap.velocity_ned
    air = sim.aircraft.velocity_ned - sim.aircraft.wind_ned
    loc = ap.location
    throttle = clamp_int(100.0 * ap.st[S_THR_OUT], 0, 100)
    return link.encoder.vfr_hud(float(np.linalg.norm(air)), float(math.hypot(v[0], v[1])),
                                _heading_cdeg(ap.euler[2]) // 100, throttle,
                                loc.alt_m if loc else 0.0, float(-v[2]))


def raw_imu(link: VehicleLink) -> bytes:
    ms = link.ap.ms
    acc = ms[M_IMU + 3:M_IMU + 6] / G0 * 1000.0
    gyr = ms[M_IMU:M_IMU + 3] * 1000.0
    mag = link.sim.last_mag_t * T_TO_MGAUSS
    ints = [clamp_int(x, -32768, 32767) for x in (*acc, *gyr, *mag)]
    return link.encoder.raw_imu(link.time_us, *ints, 0, 0)


def scaled_imu(link: VehicleLink) -> bytes:
    ms = link.ap.ms
    acc = ms[M_IMU + 3:M_IMU + 6] / G0 * 1000.0
    gyr = ms[M_IMU:M_IMU + 3] * 1000.0
    mag = link.sim.last_mag_t * T_TO_MGAUSS
    ints = [clamp_int(x, -32768, 32767) for x in (*acc, *gyr, *mag)]
    return link.encoder.scaled_imu(link.time_boot_ms, *ints, 0)


def scaled_pressure(link: VehicleLink) -> bytes:
    b = link.sim.last_baro
    if b is None:
        return link.encoder.scaled_pressure(link.time_boot_ms, 0.0, 0.0, 0, 0)
    return link.encoder.scaled_pressure(link.time_boot_ms, b.pressure_pa / 100.0, 0.0,
                                        clamp_int((b.temperature_k - 273.15) * 100, -32768, 32767), 0)


def battery_charge_state(link: VehicleLink) -> int:
    """AP_BattMonitor::get_mavlink_charge_state: the battery failsafe's level."""
    ap = link.ap
    if ap.battery.voltage_v <= 0.0:
        return M.MAV_BATTERY_CHARGE_STATE_UNHEALTHY
    return CHARGE_STATES[ap.failsafe.battery_stage]


def battery_status(link: VehicleLink) -> bytes:
    """GCS_MAVLINK::send_battery_status for SITL's analog monitor: no cell voltages, so the
    pack voltage in the first cell (UINT16_MAX in the others); function and type unknown,
    no temperature (INT16_MAX); charge_state LOW / CRITICAL after the battery failsafes."""
    ap = link.ap
    b = ap.battery
    volts = [clamp_int(b.voltage_v * 1000, 0, CELL_MV_MAX)] + [NO_CELL] * 9
    energy_hj = clamp_int(link.sim.aircraft.battery_state["used_ah"] * b.voltage_v * 36.0, 0, 2**31 - 1)
    return link.encoder.battery_status(0, M.MAV_BATTERY_FUNCTION_UNKNOWN, M.MAV_BATTERY_TYPE_UNKNOWN,
                                       NO_TEMPERATURE, volts, clamp_int(b.current_a * 100, -1, 32767),
                                       clamp_int(b.consumed_mah, 0, 2**31 - 1), energy_hj,
                                       battery_remaining_pct(link), 0, battery_charge_state(link),
                                       [0, 0, 0, 0], 0, 0)


def servo_output_raw(link: VehicleLink) -> bytes:
    cmds = link.ap.motor_commands if link.ap.armed else np.zeros(link.ap.airframe.n_motors)
    pwm = [clamp_int(1000 + 1000 * c, 0, 65535) for c in cmds[:16]]
    pwm += [0] * (16 - len(pwm))
    return link.encoder.servo_output_raw(link.time_us & 0xFFFFFFFF, 0, *pwm)


def rc_channels(link: VehicleLink) -> bytes:
    p = link.sim.pilot
    if not p.present:
        return link.encoder.rc_channels(link.time_boot_ms, 0, *([0] * 18), 0)
    chans = [clamp_int(1500 + 500 * p.roll, 800, 2200), clamp_int(1500 + 500 * p.pitch, 800, 2200),
             clamp_int(p.throttle_pwm_us, 800, 2200), clamp_int(1500 + 500 * p.yaw, 800, 2200)]
    chans += [1500] * 4 + [0] * 10
    return link.encoder.rc_channels(link.time_boot_ms, 8, *chans, 255)


def extended_sys_state(link: VehicleLink) -> bytes:
    ap = link.ap
    if not ap.armed or ap.landed:
        state = M.MAV_LANDED_STATE_ON_GROUND
    elif ap.mode == Mode.LAND or (ap.mode == Mode.RTL and getattr(ap.mode_obj, "lander", None)):
        state = M.MAV_LANDED_STATE_LANDING
    else:
        state = M.MAV_LANDED_STATE_IN_AIR
    return link.encoder.extended_sys_state(M.MAV_VTOL_STATE_UNDEFINED, state)


def nav_controller_output(link: VehicleLink) -> bytes:
    ap = link.ap
    st = ap.st
    roll_t, pitch_t, yaw_t = st[S_EUL_TGT:S_EUL_TGT + 3]
    target = st[S_POS_TGT:S_POS_TGT + 3]
    here = ap.position_ned
    dn, de = target[0] - here[0], target[1] - here[1]
    dist = math.hypot(dn, de) if ap.armed else 0.0
    bearing = int(round(math.degrees(math.atan2(de, dn)))) % 360 if dist > 0.1 else 0
    vel_t = st[S_VEL_TGT:S_VEL_TGT + 2]
    return link.encoder.nav_controller_output(math.degrees(roll_t), math.degrees(pitch_t),
                                              int(round(math.degrees(yaw_t))) % 360, bearing,
                                              clamp_int(dist, 0, 65535), float(here[2] - target[2]) if ap.armed else 0.0,
                                              float(np.linalg.norm(vel_t) - np.linalg.norm(ap.velocity_ned[0:2])) if ap.armed else 0.0,
                                              0.0)


def mission_state(link: VehicleLink) -> tuple[int, int, int]:
    ap = link.ap
    total = ap.mission.count
    runner = ap.runner
    # the item flying, else the one the mission starts (or resumes) at, as AP_Mission's
    # current nav index after MISSION_SET_CURRENT
    seq = runner.nav_seq or (min(runner.next_seq, total - 1) if total > 1 else 0)
    if total <= 1:
        state = M.MISSION_STATE_NO_MISSION
    elif ap.runner.finished:
        state = M.MISSION_STATE_COMPLETE
    elif ap.mode == link.modes.AUTO and ap.armed:
        state = M.MISSION_STATE_ACTIVE
    elif ap.runner.nav_seq:
        state = M.MISSION_STATE_PAUSED
    else:
        state = M.MISSION_STATE_NOT_STARTED
    return seq, total, state


def mission_current(link: VehicleLink) -> bytes:
    seq, total, state = mission_state(link)
    mode = 1 if link.ap.mode == link.modes.AUTO else 0
    return link.encoder.mission_current(seq, total, state, mode)


def system_time(link: VehicleLink) -> bytes:
    return link.encoder.system_time(int(time.time() * 1e6), link.time_boot_ms)


def simstate(link: VehicleLink) -> bytes:
    ac = link.sim.aircraft
    roll, pitch, yaw = ac.euler
    f = ac.specific_force
    w = ac.rates
    loc = ac.location
    return link.encoder.simstate(roll, pitch, yaw, f[0], f[1], f[2], w[0], w[1], w[2],
                                 deg_e7(loc.lat_deg), deg_e7(loc.lon_deg))


def hil_state_quaternion(link: VehicleLink) -> bytes:
    ac = link.sim.aircraft
    loc = ac.location
    v = ac.velocity_ned
    q = ac.quaternion
    w = ac.rates
    f = ac.specific_force / G0 * 1000.0
    air = float(np.linalg.norm(v - ac.wind_ned)) * 100.0
    return link.encoder.hil_state_quaternion(
        link.time_us, [float(x) for x in q], w[0], w[1], w[2], deg_e7(loc.lat_deg), deg_e7(loc.lon_deg),
        clamp_int(loc.alt_m * 1000, -2**31, 2**31 - 1), clamp_int(v[0] * 100, -32768, 32767),
        clamp_int(v[1] * 100, -32768, 32767), clamp_int(v[2] * 100, -32768, 32767),
        clamp_int(air, 0, 65535), clamp_int(air, 0, 65535),
        *(clamp_int(x, -32768, 32767) for x in f))


def home_position(link: VehicleLink) -> bytes | None:
    ap = link.ap
    if ap.home is None:
        return None
    h = ap.home
    n, e, d = ap.home_ned
    return link.encoder.home_position(deg_e7(h.lat_deg), deg_e7(h.lon_deg), clamp_int(h.alt_m * 1000, -2**31, 2**31 - 1),
                                      n, e, d, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, link.time_us)


def gps_global_origin(link: VehicleLink) -> bytes | None:
    o = link.ap.origin
    if o is None:
        return None
    return link.encoder.gps_global_origin(deg_e7(o.lat_deg), deg_e7(o.lon_deg),
                                          clamp_int(o.alt_m * 1000, -2**31, 2**31 - 1), link.time_us)


def ekf_status_report(link: VehicleLink) -> bytes:
    """EKF3's send_status_report: the filter's flags and the square roots of its
    innovation test ratios (velocity, horizontal position, height, compass; terrain 0
    without a rangefinder; airspeed)."""
    ap = link.ap
    vel, pos, hgt, mag, tas = ap.ekf_variances
    return link.encoder.ekf_status_report(ap.ekf_flags, vel, pos, hgt, mag, 0.0, tas)


def position_target_local_ned(link: VehicleLink) -> bytes:
    st = link.ap.st
    p = st[S_POS_TGT:S_POS_TGT + 3]
    v = st[S_VEL_TGT:S_VEL_TGT + 3]
    return link.encoder.position_target_local_ned(link.time_boot_ms, M.MAV_FRAME_LOCAL_NED, 0xFC0,
                                                  p[0], p[1], p[2], v[0], v[1], v[2], 0, 0, 0,
                                                  float(st[S_EUL_TGT + 2]), 0.0)


# message name -> builder; SET_MESSAGE_INTERVAL / REQUEST_MESSAGE look ids up here
BUILDERS = {
    "HEARTBEAT": heartbeat, "SYS_STATUS": sys_status, "ATTITUDE": attitude,
    "ATTITUDE_QUATERNION": attitude_quaternion, "GLOBAL_POSITION_INT": global_position_int,
    "LOCAL_POSITION_NED": local_position_ned, "GPS_RAW_INT": gps_raw_int, "VFR_HUD": vfr_hud,
    "RAW_IMU": raw_imu, "SCALED_IMU": scaled_imu, "SCALED_PRESSURE": scaled_pressure,
    "BATTERY_STATUS": battery_status, "SERVO_OUTPUT_RAW": servo_output_raw, "RC_CHANNELS": rc_channels,
    "EXTENDED_SYS_STATE": extended_sys_state, "NAV_CONTROLLER_OUTPUT": nav_controller_output,
    "MISSION_CURRENT": mission_current, "SYSTEM_TIME": system_time, "SIMSTATE": simstate,
    "HIL_STATE_QUATERNION": hil_state_quaternion, "HOME_POSITION": home_position,
    "GPS_GLOBAL_ORIGIN": gps_global_origin, "EKF_STATUS_REPORT": ekf_status_report,
    "POSITION_TARGET_LOCAL_NED": position_target_local_ned,
    "GIMBAL_DEVICE_ATTITUDE_STATUS": gimbal_device_attitude_status,
}
BUILDER_BY_ID = {getattr(M, f"MAVLINK_MSG_ID_{name}"): fn for name, fn in BUILDERS.items()}
