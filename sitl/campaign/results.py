"""A campaign's output directory: the Parquet dataset of flights and what describes it.

```
OUT/campaign.json        name, spec, fingerprint of the flight list, criteria, flights
OUT/spec.toml            the spec as it was run
OUT/flights/part-*.parquet   one file per finished task (pyarrow; written by the driver
                         alone, to a hidden temporary name then renamed: a reader never
                         sees half a file, an interrupted campaign loses no finished task)
OUT/logs/<flight_id>.mcap    recordings of the flights kept (--keep-logs)
OUT/summary.json, OUT/report.html
```
Read it with pyarrow (``pyarrow.parquet.read_table("OUT/flights")``), pandas or DuckDB
(``read_parquet('OUT/flights/*.parquet')``).
"""
from __future__ import annotations

import json
import logging
import os
from pathlib import Path

from sitl.campaign.flights import COLUMNS
from skyloop.errors import CampaignError

log = logging.getLogger(__name__)
MANIFEST = "campaign.json"
FLIGHTS_DIR = "flights"


def schema():
    import pyarrow as pa
    types = {"string": pa.string(), "float64": pa.float64(), "int64": pa.int64(), "bool": pa.bool_()}
    return pa.schema([(name, types[kind]) for name, kind in COLUMNS.items()])


def write_part(out: Path, name: str, rows: list[dict]) -> Path:
    """One task's rows as ``flights/part-NAME.parquet`` (atomically)."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    folder = Path(out) / FLIGHTS_DIR
    folder.mkdir(parents=True, exist_ok=True)
    final = folder / f"part-{name}.parquet"
    tmp = folder / f".part-{name}.parquet.tmp"
    pq.write_table(pa.Table.from_pylist(rows, schema=schema()), tmp)
    os.replace(tmp, final)
    return final


def read_flights(out: Path):
    """Every flight row of ``out`` as a pyarrow Table, in flight order; a flight found twice
    (it cannot be, short of a hand-copied part) is kept once, with a warning."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    folder = Path(out) / FLIGHTS_DIR
    parts = sorted(folder.glob("part-*.parquet")) if folder.is_dir() else []
    if not parts:
        return schema().empty_table()
    table = pa.concat_tables([pq.read_table(p, schema=schema()) for p in parts])
    ids = table.column("flight_id").to_pylist()
    index = table.column("flight_index").to_pylist()
    first: dict[str, int] = {}
    for i, fid in enumerate(ids):
        first.setdefault(fid, i)
    if len(first) < len(ids):
        log.warning("%s: %d flights appear more than once; kept the first", out, len(ids) - len(first))
    return table.take(sorted(first.values(), key=lambda i: index[i]))


def done_ids(out: Path) -> set[str]:
    return set(read_flights(out).column("flight_id").to_pylist())


def read_manifest(out: Path) -> dict:
    path = Path(out) / MANIFEST
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise CampaignError(f"{out}: not a campaign directory (no {MANIFEST})") from None
    except ValueError as exc:
        raise CampaignError(f"{path}: unreadable: {exc}") from None


def prepare(out: Path, manifest: dict, spec_text: str, resume: bool) -> None:
    """Create ``out`` for this campaign, or check that it is this campaign (``resume``)."""
    out = Path(out)
    path = out / MANIFEST
    if path.is_file():
        old = read_manifest(out)
        if not resume:
            raise CampaignError(f"{out} already holds campaign {old.get('name')!r} ({len(done_ids(out))} flights "
                                f"done): --resume to finish it, or choose another --out")
        if old.get("fingerprint") != manifest["fingerprint"]:
            raise CampaignError(f"{out}: the spec's flights differ from those of the campaign there "
                                f"(spec edited since it started?): cannot resume it with this spec")
        return
    if (out / FLIGHTS_DIR).is_dir() and any((out / FLIGHTS_DIR).iterdir()):
        raise CampaignError(f"{out} has flight results but no {MANIFEST}: choose another --out")
    out.mkdir(parents=True, exist_ok=True)
    (out / "spec.toml").write_text(spec_text)
    tmp = out / f".{MANIFEST}.tmp"
    tmp.write_text(json.dumps(manifest, indent=2))
    os.replace(tmp, path)
