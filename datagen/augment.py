"""`datagen augment`: instruction variants and low-level samples, as overlays of finished shards.

Variants: for every episode's instruction, K rephrasings from the lexicon (offline,
deterministic by seed) or an LLM (falling back to the lexicon where every candidate
fails), each checked by `language.slots.check`; accepted variants and the reasons for
every rejection go into overlay `augment-<backend>`. Low-level: shards of a task that
makes them (VLN), rolled out without low-level samples, get the windows the rollout would have cut, in overlay
`lowlevel`. Shard files are never rewritten.
"""

from __future__ import annotations

import zlib
from collections import Counter
from pathlib import Path

import pyarrow.parquet as pq

from datagen.errors import ConfigError
from datagen.language import lowlevel, slots
from datagen.identity import lowlevel_rng
from datagen.rng import make_rng
from datagen.store import layout, overlay
from datagen.store.manifest import finished_shards
from datagen.tasks import get_task

CANDIDATES = 4  # lexicon candidates tried per wanted variant (at least 12)
LLM_EXTRA = 2  # LLM candidates asked beyond K, to survive a few rejections


def variants(root: Path, k: int = 3, backend: str = "lexicon", seed: int = 0, llm=None, progress=None) -> dict:
    """Write overlay augment-<backend> for every shard; returns the summed counts."""
    if not 1 <= k <= 16:
        raise ConfigError(f"--variants must be 1-16, got {k}")
    if backend not in ("lexicon", "llm"):
        raise ConfigError(f"unknown --backend {backend!r}; use lexicon or llm")
    total = Counter()
    rejected = Counter()
    for shard, m in finished_shards(root):
        task = get_task(m.task)
        texts = pq.read_table(shard / layout.table_file("instructions")).to_pylist()
        rows = [r for r in texts if r["source"] == "generated"]
        firsts = {}
        for r in rows:  # the episode's own instruction: its first generated one
            firsts.setdefault(r["episode_id"], r)
        out = {"episode_id": [], "instruction_id": [], "source": [], "style": [], "text": []}
        counts, reasons = Counter(), Counter()
        llm_answers = {}
        if backend == "llm":
            jobs = [(r["text"], _seed(seed, r["instruction_id"], j)) for r in firsts.values() for j in range(k + LLM_EXTRA)]
            llm_answers = dict(zip(jobs, llm.many(jobs)))
        for eid, r in firsts.items():
            accepted: list[tuple[str, str]] = []
            if backend == "llm":
                for j in range(k + LLM_EXTRA):
                    cand = llm_answers[(r["text"], _seed(seed, r["instruction_id"], j))]
                    if not isinstance(cand, str):
                        reasons["llm_failed"] += 1
                        continue
                    _consider(r, task, cand, "augmented:llm", accepted, reasons, k)
                if len(accepted) < k:
                    counts["lexicon_fallback"] += 1
            rng = make_rng(seed, "augment", eid)
            for _ in range(max(12, CANDIDATES * k)):
                if len(accepted) >= k:
                    break
                _consider(r, task, task.rephrase(rng, r["text"], r["style"]), "augmented:lexicon", accepted,
                          reasons, k)
            for j, (text, source) in enumerate(accepted):
                out["episode_id"].append(eid)
                out["instruction_id"].append(f"{r['instruction_id']}-v{j + 1}")
                out["source"].append(source)
                out["style"].append(r["style"])
                out["text"].append(text)
            counts["episodes"] += 1
            counts["accepted"] += len(accepted)
            counts["episodes_with_all_variants"] += len(accepted) == k
        overlay.write(shard, f"augment-{backend}", {"instructions": out},
                      {"kind": "augment", "backend": backend, "variants": k, "seed": seed,
                       "counts": dict(counts), "rejected": dict(reasons)})
        total.update(counts)
        rejected.update(reasons)
        if progress:
            progress(shard.name)
    return {"counts": dict(total), "rejected": dict(rejected)}


def _consider(row: dict, task, cand: str, source: str, accepted: list, reasons: Counter, k: int) -> None:
    if len(accepted) >= k:
        return
    why = slots.check(row["text"], cand, task.slot_families, {t for t, _ in accepted})
    if why is None:
        accepted.append((cand.strip(), source))
    else:
        reasons[why] += 1


def _seed(seed: int, instruction_id: str, j: int) -> int:
    return (zlib.crc32(f"{seed}:{instruction_id}:{j}".encode()) & 0x7FFFFFFF)


def lowlevel_overlays(root: Path, share: float = lowlevel.PAPER_SHARE, progress=None) -> dict:
    """Overlay `lowlevel` on VLN shards that hold no low-level samples yet."""
    if not 0.0 < share <= 1.0:
        raise ConfigError(f"--lowlevel-share must be within 0-1 (and above 0), got {share}")
    counts = Counter()
    for shard, m in finished_shards(root):
        if not get_task(m.task).makes_lowlevel or m.dagger:
            continue
        kinds = set(pq.read_table(shard / layout.table_file("samples"), columns=["kind"]).column("kind").to_pylist())
        if "lowlevel" in kinds:
            counts["shards_with_lowlevel_already"] += 1
            continue
        episodes = pq.read_table(shard / layout.table_file("episodes"),
                                 columns=["episode_id", "episode_index"]).to_pylist()
        frames = pq.read_table(shard / layout.table_file("frames"), columns=["episode_id", "step", "action"]
                               ).to_pydict()
        actions: dict[str, list[int]] = {}
        for eid, a in zip(frames["episode_id"], frames["action"]):
            actions.setdefault(eid, []).append(a)
        samples, instructions = {}, {}
        for ep in episodes:
            eid = ep["episode_id"]
            rng = lowlevel_rng(m.seed, m.split, ep["episode_index"])
            windows = lowlevel.cut(eid, actions[eid], rng, share)
            for table, part in (("samples", lowlevel.sample_rows(eid, m.task, actions[eid], windows)),
                                ("instructions", lowlevel.instruction_rows(eid, windows))):
                dest = samples if table == "samples" else instructions
                for key, col in part.items():
                    dest.setdefault(key, []).extend(col)
            counts["windows"] += len(windows)
        if samples.get("sample_id"):
            overlay.write(shard, "lowlevel", {"samples": samples, "instructions": instructions},
                          {"kind": "lowlevel", "share": share, "counts": {"samples": len(samples["sample_id"])}})
            counts["samples"] += len(samples["sample_id"])
            counts["shards"] += 1
        if progress:
            progress(shard.name)
    return dict(counts)
