"""A checked spec expanded to its flights: cells (every combination of the grid axes) x
seeds, each flight's seed and drawn values derived from the campaign seed.

Seeds come from :class:`numpy.random.SeedSequence`: flight ``k`` of a cell uses
``SeedSequence(campaign_seed, spawn_key=(cell_key, k))``, whose two children give the
simulation seed (the ``--seed`` of its ``skyloop fly`` command) and the generator of the
values the spec draws per flight.  ``cell_key`` is a CRC of the cell's description, not
its position in the grid, so adding an axis value leaves the other cells' flights as they
were, and a campaign reruns identically.
"""
from __future__ import annotations

import hashlib
import itertools
import zlib
from pathlib import Path

import numpy as np

from sitl.campaign.flights import Flight
from sitl.campaign.spec import CampaignSpec, Failure, Uniform

DRAW_DECIMALS = 2        # drawn values are rounded so the rerun command stays readable


def _axis(value) -> list:
    return value if isinstance(value, list) else [value]


def _label(value) -> str:
    return "*" if isinstance(value, Uniform) else f"{value:g}" if isinstance(value, float) else str(value)


def cells(spec: CampaignSpec) -> list[dict]:
    """Every combination of the grid axes, in spec order; a Uniform stays one 'axis value'."""
    axes = {"vehicle": spec.vehicles, "mission": list(range(len(spec.missions)))}
    axes.update({k: _axis(v) for k, v in spec.conditions.items()})
    axes["turbulence"] = spec.turbulence
    axes.update({f"param:{k}": _axis(v) for k, v in spec.param_axes.items()})
    axes["failure"] = list(range(len(spec.failures)))
    names = list(axes)
    return [dict(zip(names, combo)) for combo in itertools.product(*axes.values())]


def cell_label(spec: CampaignSpec, cell: dict) -> str:
    parts = [cell["vehicle"], Path(spec.missions[cell["mission"]]).name]
    parts += [f"wind {_label(cell['wind_speed_m_s'])}@{_label(cell['wind_dir_deg'])}",
              f"turb {cell['turbulence']}"]
    if cell["gust_m_s"] != 0.0:
        parts.append(f"gust {_label(cell['gust_m_s'])}@{_label(cell['gust_dir_deg'])}")
    parts += [f"{k[6:]}={_label(v)}" for k, v in cell.items() if k.startswith("param:")]
    parts.append(spec.failures[cell["failure"]].name)
    return " | ".join(parts)


def _draw(value, rng: np.random.Generator) -> float:
    if isinstance(value, Uniform):
        return round(float(rng.uniform(value.low, value.high)), DRAW_DECIMALS)
    return value


def flights(spec: CampaignSpec) -> list[Flight]:
    """The campaign's flights in a fixed order (cell by cell, seed by seed)."""
    from vehicles.wind import turbulence_level
    out = []
    for cell in cells(spec):
        label = cell_label(spec, cell)
        key = zlib.crc32(label.encode())
        failure = spec.failures[cell["failure"]]
        for k in range(spec.seeds):
            sim_ss, draw_ss = np.random.SeedSequence(spec.seed, spawn_key=(key, k)).spawn(2)
            rng = np.random.default_rng(draw_ss)
            # draws in a fixed order: conditions, parameters, failure
            c = {name: _draw(cell[name], rng) for name in spec.conditions}
            if c["wind_speed_m_s"] == 0.0:
                c["wind_dir_deg"] = 0.0             # as `skyloop fly` without --wind
            params = {**spec.params, **{n[6:]: _draw(v, rng) for n, v in cell.items() if n.startswith("param:")}}
            fail_motor, set_at, gcs_loss_s, fparams = _failure(failure, rng)
            params.update(fparams)
            gust = ((c["gust_m_s"], c["gust_dir_deg"], c["gust_start_s"], c["gust_duration_s"])
                    if c["gust_m_s"] > 0.0 else None)
            out.append(Flight(
                flight_id=f"{key:08x}-{k:05d}", flight_index=len(out), cell=label, vehicle=cell["vehicle"],
                mission=spec.missions[cell["mission"]], mission_path=str(spec.mission_paths[cell["mission"]]),
                seed_index=k, seed=int(sim_ss.generate_state(1, np.uint32)[0]),
                wind_speed_m_s=c["wind_speed_m_s"], wind_dir_deg=c["wind_dir_deg"],
                turbulence=cell["turbulence"], turbulence_w20_m_s=turbulence_level(cell["turbulence"]),
                gust=gust, failure=failure.name, fail_motor=fail_motor, set_at=set_at,
                gcs_loss_s=gcs_loss_s, params=tuple(sorted((n, float(v)) for n, v in params.items())),
                timeout_s=spec.timeout_s))
    return out


def _failure(f: Failure, rng: np.random.Generator):
    fail_motor = (f.fail_motor[0], _draw(f.fail_motor[1], rng)) if f.fail_motor else None
    set_at = tuple((_draw(t, rng), name, value) for t, name, value in f.set_at)
    gcs = _draw(f.gcs_loss_s, rng) if f.gcs_loss_s is not None else None
    return fail_motor, set_at, gcs, dict(f.params)


def fingerprint(flight_list: list[Flight]) -> str:
    """A digest of every flight's definition: a resumed campaign must be the same one."""
    h = hashlib.sha256()
    for f in flight_list:
        h.update(repr((f.flight_id, f.vehicle, f.mission, f.seed, f.wind_speed_m_s, f.wind_dir_deg,
                       f.turbulence, f.gust, f.fail_motor, f.set_at, f.gcs_loss_s, f.params,
                       f.timeout_s)).encode())
    return h.hexdigest()
