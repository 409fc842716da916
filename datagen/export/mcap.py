"""`datagen export --format mcap`: MCAP logs made from an existing dataset, one per shard.

The scene is regenerated from the episode's scene seed (same seed, same scene); episodes
of a user's own scene (no seed) are logged without walls, objects and map.
"""

from __future__ import annotations

import json
from pathlib import Path

import pyarrow.parquet as pq

from datagen.errors import StoreError
from datagen.shard import occupancy_of
from datagen.store import layout
from datagen.store.mcap_sink import McapSink
from datagen.store.reader import open_dataset
from datagen.tasks import TASKS
from datagen.world import markup, scenegen
from datagen.world.embodiment import RADIUS_M



def export_mcap(root: Path, out: Path, episodes: list[str] | None = None, progress=None) -> list[Path]:
    """One MCAP per shard (of the `episodes` asked for); `progress(shard)` as each is begun."""
    ds = open_dataset(root)
    wanted = set(episodes or [])
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for shard in ds.shards():
        if progress:
            progress(shard.name)
        eps = pq.read_table(shard.path / layout.table_file("episodes")).to_pylist()
        if wanted:
            eps = [e for e in eps if e["episode_id"] in wanted]
        if not eps:
            continue
        radius = shard.manifest.config.get("radius_m", RADIUS_M)[1]
        frames_file = pq.ParquetFile(shard.path / layout.table_file("frames"))
        all_ids = pq.read_table(shard.path / layout.table_file("episodes"), columns=["episode_id"]).column(0).to_pylist()
        samples = pq.read_table(shard.path / layout.table_file("samples"), columns=["episode_id", "kind", "step", "actions"])
        labels: dict[str, dict[int, list]] = {}
        for row in samples.to_pylist():
            if row["kind"] == "nav":
                labels.setdefault(row["episode_id"], {})[row["step"]] = row["actions"]
        path = out / f"{shard.name}.mcap"
        tmp = path.with_name(path.name + ".tmp")
        spec_cache: dict = {}
        with McapSink(tmp) as sink:
            for ep in eps:
                k = all_ids.index(ep["episode_id"])
                frames = frames_file.read_row_group(k, columns=["step", "rgb", "x", "y", "yaw", "action"]).to_pydict()
                seed = ep["scene_seed"]
                if seed is None:
                    raise StoreError(f"{ep['episode_id']} ran in a user scene; MCAP export needs generated scenes")
                if seed not in spec_cache:
                    spec = scenegen.generate(seed, max_radius=scenegen.radius_for(radius))
                    spec_cache = {seed: (markup.scene_entities(spec), occupancy_of(spec))}
                entities, occ = spec_cache[seed]
                lab = labels.get(ep["episode_id"], {})
                task = TASKS.get(ep["task"])  # a task this process has not registered adds nothing
                moving = task.moving_entities(json.loads(ep["goal"] or "{}")) if task else None
                sink.add_episode(ep, frames, [lab.get(t) for t in frames["step"]], entities, occ, moving)
        tmp.replace(path)
        written.append(path)
    if wanted and not written:
        raise StoreError(f"none of the episodes {sorted(wanted)[:3]}... is in {root}")
    return written
