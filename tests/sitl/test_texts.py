"""STATUSTEXT a ground station shows: a takeoff is said once ("Takeoff to N m"), not
twice ("takeoff" and "Takeoff to N m")."""
import time

from sitl.testing import sitl_instance


def test_a_guided_takeoff_is_announced_once():
    with sitl_instance("quad-x", speedup=10, seed=2) as s:
        s.wait_heartbeat()
        s.set_mode("GUIDED")
        s.arm()
        s.takeoff(8)
        texts, end = [], time.monotonic() + 8
        while time.monotonic() < end and "Takeoff complete" not in texts:
            msg = s.mav.recv_match(type="STATUSTEXT", blocking=True, timeout=0.2)
            if msg is not None:
                texts.append(msg.text)
    takeoff = [t for t in texts if "takeoff" in t.lower() and t != "Takeoff complete"]
    assert takeoff == ["Takeoff to 8.0 m"], texts
