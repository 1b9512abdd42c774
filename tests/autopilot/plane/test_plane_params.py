"""An aircraft's parameter table is ArduPlane's (the shared set and the plane's own, no
ArduCopter controller, motor or waypoint-navigation parameter), and a copter's table has
none of the plane's -- what a ground station lists for each is what ArduPilot would show."""
from autopilot.params import COMMON_PARAMS, COPTER_PARAMS, PARAMS, ParameterTable
from autopilot.plane.params import PLANE_PARAMS, PLANE_TABLE, plane_table

COPTER_ONLY = {d.name for d in COPTER_PARAMS}
PLANE_ONLY = {d.name for d in PLANE_PARAMS} - {d.name for d in COMMON_PARAMS}


def test_copter_and_plane_sets_are_apart():
    """No name is both a copter's own and a plane's own; the copter table is the shared
    set and the copter's."""
    assert not COPTER_ONLY & {d.name for d in PLANE_PARAMS}
    assert {d.name for d in PARAMS} == COPTER_ONLY | {d.name for d in COMMON_PARAMS}


def test_a_copter_lists_no_arduplane_parameter():
    for vehicle in ("quad-x", "hexa-x", "y6"):
        names = set(ParameterTable.for_vehicle(vehicle).names())
        assert not names & PLANE_ONLY, vehicle
        assert {"ATC_RAT_RLL_P", "MOT_THST_HOVER", "WPNAV_SPEED", "RTL_ALT"} <= names


def test_an_aircraft_lists_arduplanes_parameters_only():
    for vehicle in ("aerosonde", "trainer"):
        table = plane_table(vehicle)
        names = set(table.names())
        assert not names & COPTER_ONLY, (vehicle, sorted(names & COPTER_ONLY)[:10])
        assert {"RLL2SRV_TCONST", "TECS_CLMB_MAX", "NAVL1_PERIOD", "LAND_FLARE_ALT", "RTL_ALTITUDE",
                "EK3_GYRO_P_NSE", "ARMING_CHECK", "BATT_CAPACITY"} <= names
        # ArduPlane's meaning of a shared name wins
        assert table.defs["BATT_FS_LOW_ACT"].default == 0 and table.defs["FENCE_ACTION"].max == 7
    assert len({d.name for d in PLANE_TABLE}) == len(PLANE_TABLE)


def test_the_aerosonde_flies_from_its_own_table():
    """The plane room's autopilot is built on the plane table (a copter parameter read
    anywhere in its code path would raise)."""
    from sitl.simulation import SimConfig, Simulation
    sim = Simulation(SimConfig(vehicle="aerosonde", seed=0))
    assert not set(sim.autopilot.params.names()) & COPTER_ONLY
    assert sim.wait_ready(60.0)
    sim.run_for(2.0)
