"""A flight's SimConfig with a payload survives the recording's JSON (re-simulation needs it)."""
import json

from sitl.recording.config import config_from_dict, config_to_dict
from sitl.simulation import SimConfig
from vehicles.payload import PayloadSpec


def test_payload_round_trips_through_the_recorded_config():
    cfg = SimConfig(seed=4, payload=PayloadSpec(0.35, drop_m=1.2, inertia_kg_m2=(0.001, 0.001, 0.002)))
    back = config_from_dict(json.loads(json.dumps(config_to_dict(cfg))))
    assert back == cfg
    assert config_from_dict(json.loads(json.dumps(config_to_dict(SimConfig())))).payload is None
