"""Auxiliary outputs and what drives them: servo channels, relays, their repeat events
(ArduPilot's SRV_Channels and AP_ServoRelayEvents), the gripper (AP_Gripper, servo type)
and the parachute (AP_Parachute).

Outputs 1-8 are the main outputs: the motors (one per rotor) and free channels after
them; 9-16 are auxiliary outputs whose job ``SERVOn_FUNCTION`` names.  ``pwm[n - 1]`` is
what output n sends (0: no pulse) -- what the simulator reads to work the gripper.
Updated at the slow-loop rate on simulation time.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass

from autopilot.io import Severity

log = logging.getLogger(__name__)
N_OUTPUTS = 16
N_MAIN_OUTPUTS = 8
N_RELAYS = 6
FUNC_NONE, FUNC_MANUAL = 0, 1
FUNC_MOUNT_YAW, FUNC_MOUNT_PITCH, FUNC_MOUNT_ROLL = 6, 7, 8
FUNC_CAMERA_TRIGGER, FUNC_PARACHUTE, FUNC_GRIPPER = 10, 27, 28
FUNC_MOTOR1 = 33
# functions DO_SET_SERVO may override (AP_ServoRelayEvents::do_set_servo)
OVERRIDABLE = {FUNC_NONE, FUNC_MANUAL, FUNC_GRIPPER}
SERVO_ACTUATION_S = 0.5       # AP_Gripper_Servo's SERVO_ACTUATION_TIME
TRIM_PWM = 1500               # SERVOn_TRIM default: where a repeated servo returns to


@dataclass
class Repeat:
    """A DO_REPEAT_SERVO / DO_REPEAT_RELAY in progress."""

    kind: str                 # "servo" or "relay"
    target: int               # output (1-based) or relay (0-based)
    pwm: int
    toggles_left: int
    half_period_s: float
    next_s: float


class Gripper:
    """A servo gripper on every output with SERVOn_FUNCTION 28: grab / release PWM, and
    ``released()`` / ``grabbed()`` once the servo had time to move."""

    def __init__(self, outputs: "ServoOutputs") -> None:
        self.outputs = outputs
        self.state = "neutral"
        self._since_s = -1e9

    @property
    def valid(self) -> bool:
        return self.outputs.params["GRIP_ENABLE"] == 1

    def _act(self, state: str, pwm_param: str) -> None:
        if not self.valid:
            return
        self.state = state
        self._since_s = self.outputs.ap.time_s
        self.outputs.set_function(FUNC_GRIPPER, int(self.outputs.params[pwm_param]))

    def release(self) -> None:
        self._act("released", "GRIP_RELEASE")

    def grab(self) -> None:
        self._act("grabbed", "GRIP_GRAB")

    def _settled(self, state: str) -> bool:
        return self.state == state and self.outputs.ap.time_s - self._since_s >= SERVO_ACTUATION_S

    def released(self) -> bool:
        return self._settled("released")

    def grabbed(self) -> bool:
        return self._settled("grabbed")

    def update(self) -> None:
        autoclose = self.outputs.params["GRIP_AUTOCLOSE"]
        if autoclose > 0 and self.state == "released" and \
                self.outputs.ap.time_s - self._since_s >= autoclose:
            self.grab()


class Parachute:
    """Enabled by CHUTE_ENABLED or DO_PARACHUTE; a release above CHUTE_ALT_MIN drives the
    parachute outputs to CHUTE_SERVO_ON (AP_Parachute::release)."""

    def __init__(self, outputs: "ServoOutputs") -> None:
        self.outputs = outputs
        self.enabled = outputs.params["CHUTE_ENABLED"] == 1
        self.released = False

    def release(self) -> bool:
        ap = self.outputs.ap
        if not self.enabled:
            return False
        alt_min = self.outputs.params["CHUTE_ALT_MIN"]
        if ap.armed and not ap.landed and alt_min > 0 and ap.altitude_above_home_m < alt_min:
            ap.text("Parachute: Too low", Severity.CRITICAL)
            return False
        self.released = True
        ap.text("Parachute: Released", Severity.CRITICAL)
        self.outputs.set_function(FUNC_PARACHUTE, int(self.outputs.params["CHUTE_SERVO_ON"]))
        return True


class ServoOutputs:
    """The 16 outputs, 6 relays, their repeat events, the gripper and the parachute."""

    def __init__(self, ap, n_motors: int) -> None:
        self.ap = ap
        self.params = ap.params
        self.n_motors = n_motors
        self.pwm = [0] * N_OUTPUTS
        self.relays = [False] * N_RELAYS
        self.repeat: Repeat | None = None
        self.gripper = Gripper(self)
        self.parachute = Parachute(self)
        if self.gripper.valid:
            self.set_function(FUNC_GRIPPER, int(self.params["GRIP_NEUTRAL"]))
        self.set_function(FUNC_PARACHUTE, int(self.params["CHUTE_SERVO_OFF"]))

    # -- channels ------------------------------------------------------------------------
    def function(self, output: int) -> int:
        """SERVOn_FUNCTION of output n (1-based); the motor outputs report ArduPilot's Motor1.."""
        if output <= self.n_motors:
            return FUNC_MOTOR1 + output - 1
        name = f"SERVO{output}_FUNCTION"
        return int(self.params[name]) if name in self.params else FUNC_NONE

    def outputs_with(self, function: int) -> list[int]:
        return [n for n in range(1, N_OUTPUTS + 1) if self.function(n) == function]

    def set_function(self, function: int, pwm: int) -> None:
        for n in self.outputs_with(function):
            self.pwm[n - 1] = pwm

    # -- AP_ServoRelayEvents ---------------------------------------------------------------
    def set_servo(self, output: int, pwm: int) -> bool:
        if not 1 <= output <= N_OUTPUTS:
            return False
        if self.function(output) not in OVERRIDABLE:
            self.ap.text(f"ServoRelayEvent: Channel {output} is already in use")
            return False
        if self.repeat is not None and self.repeat.kind == "servo" and self.repeat.target == output:
            self.repeat = None
        self.pwm[output - 1] = pwm
        return True

    def set_relay(self, relay: int, state: int) -> bool:
        if not 0 <= relay < N_RELAYS:
            return False
        if self.repeat is not None and self.repeat.kind == "relay" and self.repeat.target == relay:
            self.repeat = None
        self.relays[relay] = (not self.relays[relay]) if state == 2 else bool(state)
        return True

    def repeat_servo(self, output: int, pwm: int, count: int, cycle_s: float) -> bool:
        if not self.set_servo(output, pwm):
            return False
        self._start_repeat("servo", output, pwm, count, cycle_s)
        return True

    def repeat_relay(self, relay: int, count: int, cycle_s: float) -> bool:
        if not 0 <= relay < N_RELAYS:
            return False
        self.relays[relay] = not self.relays[relay]
        self._start_repeat("relay", relay, 0, count, cycle_s)
        return True

    def _start_repeat(self, kind: str, target: int, pwm: int, count: int, cycle_s: float) -> None:
        half = max(0.02, cycle_s / 2.0)
        # the first toggle has been made: 2 count - 1 more
        self.repeat = Repeat(kind, target, pwm, max(0, 2 * count - 1), half, self.ap.time_s + half)

    def update(self) -> None:
        r = self.repeat
        t = self.ap.time_s
        while r is not None and r.toggles_left > 0 and t >= r.next_s:
            if r.kind == "servo":
                i = r.target - 1
                self.pwm[i] = TRIM_PWM if self.pwm[i] == r.pwm else r.pwm
            else:
                self.relays[r.target] = not self.relays[r.target]
            r.toggles_left -= 1
            r.next_s += r.half_period_s
        if r is not None and r.toggles_left == 0:
            self.repeat = None
        self.gripper.update()
