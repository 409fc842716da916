"""MCAP logs: whole, indexed, Foxglove schemas, same JPEG bytes and same samples as Parquet."""

import base64
import json
import os

import jsonschema
import pytest
from mcap.reader import make_reader

from datagen import cli
from datagen.store import well_known as wk
from datagen.store.mcap_reader import check, nav_samples
from tests.conftest import rollout
from tests.helpers import read_all


@pytest.fixture(scope="module")
def mcap_dataset(tmp_path_factory):
    out = tmp_path_factory.mktemp("mcap")
    assert rollout(out, "--shards", "1", "--episodes-per-shard", "2", "--workers", "1", "--mcap") == 0
    return out


def _mcap_file(root):
    return next((root / "shards").glob("*/episodes.mcap"))


def test_mcap_is_whole_indexed_and_has_the_channels(mcap_dataset):
    path = _mcap_file(mcap_dataset)
    counts = check(path)
    frames = read_all(mcap_dataset, "frames").num_rows
    assert counts[wk.TOPIC_RGB] == counts[wk.TOPIC_STEP] == frames and counts[wk.TOPIC_TF] == 2 * frames
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        topics = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
        assert topics == wk.SCHEMA_OF_TOPIC
        assert all(c.compression == "zstd" for c in summary.chunk_indexes)
        meta = [m for m in reader.iter_metadata() if m.name == wk.EPISODE_METADATA]
        assert len(meta) == 2 and {"id", "task", "instruction", "success"} <= set(meta[0].metadata)


def test_every_message_validates_against_its_schema(mcap_dataset):
    validators = {name: jsonschema.Draft202012Validator(wk.schema_json(name)) for name in wk.SCHEMA_OF_TOPIC.values()}
    last = -1
    with open(_mcap_file(mcap_dataset), "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=True):
            validators[schema.name].validate(json.loads(message.data))
            assert message.log_time >= last  # episodes end to end in log time
            last = message.log_time


def test_images_are_the_parquet_jpeg_bytes(mcap_dataset):
    frames = read_all(mcap_dataset, "frames").column("rgb").to_pylist()
    with open(_mcap_file(mcap_dataset), "rb") as f:
        images = [base64.b64decode(json.loads(m.data)["data"])
                  for _, _, m in make_reader(f).iter_messages(topics=[wk.TOPIC_RGB], log_time_order=True)]
    assert images == frames


def test_samples_from_mcap_equal_samples_from_parquet(mcap_dataset):
    cols = ["sample_id", "episode_id", "start_step", "step", "instruction", "actions"]
    rows = [r for r in read_all(mcap_dataset, "samples").to_pylist() if r["kind"] == "nav"]  # MCAP: nav samples
    parquet = sorted(({k: r[k] for k in cols} for r in rows), key=lambda r: r["sample_id"])
    from_mcap = sorted(nav_samples(_mcap_file(mcap_dataset)), key=lambda r: r["sample_id"])
    assert from_mcap == parquet


def test_export_makes_the_same_log_from_parquet(mcap_dataset, tmp_path):
    assert cli.main(["export", str(mcap_dataset), "--format", "mcap", "--out", str(tmp_path / "x")]) == 0
    exported = next((tmp_path / "x").glob("*.mcap"))
    assert check(exported) == check(_mcap_file(mcap_dataset))
    assert nav_samples(exported) == nav_samples(_mcap_file(mcap_dataset))


def test_validate_names_a_truncated_mcap(mcap_dataset, tmp_path, capsys):
    import shutil

    copy = shutil.copytree(mcap_dataset, tmp_path / "copy")
    path = _mcap_file(copy)
    os.truncate(path, path.stat().st_size // 2)
    assert cli.main(["validate", str(copy)]) == 1
    assert "episodes.mcap" in capsys.readouterr().out
