"""The training reader and `datagen validate`, on a real 2-shard dataset."""

import json
import os

import numpy as np
import pytest

from datagen import cli
from datagen.errors import StoreError
from datagen.store import open_dataset
from datagen.store.jpeg import decode_jpeg
from tests.helpers import read_all


def test_reader_yields_every_sample_with_its_video(reference):
    manifests = [json.loads(p.read_text()) for p in (reference / "shards").glob("*/manifest.json")]
    expected = sum(m["counts"]["samples"] for m in manifests)
    frames = read_all(reference, "frames").select(["episode_id", "step", "rgb"]).to_pylist()
    by_key = {(f["episode_id"], f["step"]): f["rgb"] for f in frames}
    ds = open_dataset(reference)
    assert len(ds) == expected
    seen = 0
    for episode in ds.episodes():
        assert episode.frames.shape[0] == episode.info["num_frames"]
        for s in episode.samples:
            seen += 1
            assert s.video.shape[0] == s.step - s.start_step + 1
            assert np.array_equal(s.video[-1], decode_jpeg(by_key[(s.episode_id, s.step)], "test"))
    assert seen == expected


def test_sample_by_id_and_filters(reference):
    ds = open_dataset(reference)
    some = next(iter(ds.episodes())).samples[3]
    again = ds.sample(some.sample_id)
    assert again.actions == some.actions and np.array_equal(again.video, some.video)
    assert list(ds.episodes(task="objectnav")) == []
    assert len(ds.shards(split="train")) == 2
    with pytest.raises(StoreError, match="no sample"):
        ds.sample("nope-nav-0-0")


def test_validate_passes_on_a_fresh_dataset(reference, capsys):
    assert cli.main(["validate", str(reference)]) == 0
    assert ": ok" in capsys.readouterr().out


def _first_shard(root):
    return sorted(p for p in (root / "shards").iterdir())[0]


def _flip_byte(path, offset):
    data = bytearray(path.read_bytes())
    data[offset] ^= 0xFF
    path.write_bytes(bytes(data))


@pytest.mark.parametrize("damage, file", [
    (lambda d: _flip_byte(d / "frames.parquet", (d / "frames.parquet").stat().st_size // 2), "frames.parquet"),
    (lambda d: os.remove(d / "manifest.json"), "manifest.json"),
    (lambda d: os.truncate(d / "samples.parquet", (d / "samples.parquet").stat().st_size // 2), "samples.parquet"),
])
def test_validate_names_the_damaged_file(dataset_copy, damage, file, capsys):
    shard = _first_shard(dataset_copy)
    damage(shard)
    assert cli.main(["validate", str(dataset_copy)]) == 1
    out = capsys.readouterr().out
    assert f"FAULT {shard.name}/{file}" in out


def test_reader_raises_datagen_error_naming_the_file(dataset_copy):
    shard = _first_shard(dataset_copy)
    os.truncate(shard / "frames.parquet", 100)
    with pytest.raises(StoreError, match="frames.parquet"):
        for _ in open_dataset(dataset_copy).episodes():
            pass


def test_view_writes_a_video(reference, tmp_path):
    import av

    ds = open_dataset(reference)
    ep = next(iter(ds.episodes()))
    out = tmp_path / "ep.mp4"
    assert cli.main(["view", str(reference), "--episode", ep.episode_id, "--out", str(out)]) == 0
    with av.open(str(out)) as c:
        assert sum(1 for _ in c.decode(video=0)) == ep.info["num_frames"]
