"""The devices a mission works besides the motors -- camera, gimbal, auxiliary outputs,
relays, gripper, parachute -- as ArduPilot's libraries drive them (AP_Camera, AP_Mount,
SRV_Channels / AP_ServoRelayEvents, AP_Gripper, AP_Parachute).  Vehicle independent; they
see the autopilot through :class:`autopilot.api.AutopilotApi` and are updated at its
slow-loop rate.  Their outputs (PWM per output, gimbal joint targets, CAMERA events) are
what the simulator reads; they never touch the physics themselves."""
from autopilot.devices.camera import Camera
from autopilot.devices.mount import Mount
from autopilot.devices.servos import ServoOutputs


class Devices:
    def __init__(self, ap, n_motors: int) -> None:
        self.camera = Camera(ap)
        self.mount = Mount(ap)
        self.servos = ServoOutputs(ap, n_motors)

    def update(self, dt: float) -> None:
        self.servos.update()
        self.camera.update()
        self.mount.update(dt)


__all__ = ["Camera", "Devices", "Mount", "ServoOutputs"]
