"""`datagen stats`: what a dataset holds and whether it is healthy, from its columns alone.

Reads only the columns each figure needs (never a JPEG): sample mix, video and episode
lengths, label balance (beside NaVid's forward:left:right:stop = 3.5:2:2:1.5), expert
quality, and the language of the instructions. `compute` returns plain data (for
--json); `render_table`, `write_plots` and `write_markdown` present it.
"""

from __future__ import annotations

import collections
import json
import re
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from datagen.errors import StoreError
from datagen.store import layout, overlay
from datagen.store.reader import open_dataset
from datagen.store.labels import TOKENS
from datagen.tasks import TASKS

NAVID_BALANCE = {"forward": 3.5, "left": 2.0, "right": 2.0, "stop": 1.5}
VIDEO_BINS = [1, 2, 4, 8, 16, 32, 64, 128, 256, 512, 1024]
WORDS_BINS = [0, 5, 10, 20, 40, 80, 160, 320]
STOP_WORDS = set("""a an the and then to of in on at by for with from into out up you your it its is are be
this that there here as or so when until now will should have has do go walk turn stop""".split())
DISTINCT_SAMPLE = 2000


def _table(shards, name: str, columns: list[str]) -> pa.Table:
    """One table over shards, with the rows their overlays add (variants, low-level samples)."""
    parts = []
    for s in shards:
        path = s.path / layout.table_file(name)
        try:
            parts.append(pq.read_table(path, columns=columns))
        except (OSError, pa.ArrowException) as e:
            raise StoreError(f"{path}: cannot be read ({str(e).splitlines()[0]}); run `datagen validate`") from None
        for o in overlay.names(s.path) if name in overlay.TABLES else ():
            extra = overlay.read(s.path, o, name, columns)
            if extra is not None:
                parts.append(extra)
    if not parts:
        return pa.table({c: [] for c in columns})
    return pa.concat_tables(parts)


def _words(text: str) -> list[str]:
    return re.findall(r"[a-z]+", text.lower())


def language(texts: list[str], rng_seed: int = 0) -> dict:
    words = [_words(t) for t in texts]
    vocab = collections.Counter(w for ws in words for w in ws)
    top = [(w, c) for w, c in vocab.most_common() if w not in STOP_WORDS][:30]
    lengths = np.array([len(ws) for ws in words]) if words else np.zeros(0, int)
    out = {"instructions": len(texts), "unique_ratio": len(set(texts)) / max(len(texts), 1),
           "vocabulary": len(vocab), "top_words": top,
           "length_hist": np.histogram(lengths, WORDS_BINS)[0].tolist(),
           "mean_words": float(lengths.mean()) if len(lengths) else 0.0}
    grams: dict[int, set] = {n: set() for n in (1, 2, 3, 4)}
    for ws in set(tuple(w) for w in words):  # repeated instructions add no new n-grams
        for n, seen in grams.items():
            seen.update(zip(*(ws[k:] for k in range(n))))
    for n, seen in grams.items():
        out[f"distinct_{n}grams"] = len(seen)
    # distinct-n on an equal-size sample, so corpora of different sizes compare
    rng = np.random.default_rng(rng_seed)
    pick = rng.choice(len(words), size=min(DISTINCT_SAMPLE, len(words)), replace=False) if words else []
    for n in (1, 2):
        grams = [tuple(words[k][i:i + n]) for k in pick for i in range(len(words[k]) - n + 1)]
        out[f"distinct_{n}"] = len(set(grams)) / max(len(grams), 1)
    return out


def compute(root: str | Path, progress=None) -> dict:
    """Every figure of `datagen stats`; `progress(shard)` as each shard's kinds are counted."""
    ds = open_dataset(root)
    shards = ds.shards()
    size = sum(f.stat().st_size for s in shards for f in s.path.iterdir())
    samples = _table(shards, "samples", ["task", "start_step", "step", "actions"])
    episodes = _table(shards, "episodes", ["episode_id", "task", "source", "split", "scene_seed", "num_frames",
                                           "success", "spl", "path_length", "geodesic_distance", "metrics"])
    instructions = _table(shards, "instructions", ["episode_id", "source", "style", "text"])
    out: dict = {"root": str(root), "shards": len(shards), "bytes": size,
                 "samples": samples.num_rows, "episodes": episodes.num_rows}
    # the mix: a shard holds one task, source and split, so counting kinds per shard is enough
    mix: collections.Counter = collections.Counter()
    for shard in shards:
        m = shard.manifest
        kinds = pc.value_counts(_table([shard], "samples", ["kind"]).column("kind")).to_pylist()
        for kv in kinds:
            source = "lowlevel" if kv["values"] == "lowlevel" else m.source
            mix[(m.task, source, m.split)] += kv["counts"]
        if progress:
            progress(shard.name)
    out["mix"] = [{"task": t, "source": so, "split": sp, "samples": n} for (t, so, sp), n in sorted(mix.items())]
    by = episodes.group_by(["task", "source", "split"]).aggregate([("episode_id", "count")])
    out["episodes_by"] = sorted(({"task": r["task"], "source": r["source"], "split": r["split"],
                                  "episodes": r["episode_id_count"]} for r in by.to_pylist()),
                                key=lambda r: (r["task"], r["source"], r["split"]))
    out["scenes"] = len(pc.unique(pc.drop_null(episodes.column("scene_seed"))))
    # per task: video lengths, episode lengths, labels, expert quality
    video = pc.subtract(samples.column("step"), samples.column("start_step")).to_numpy() + 1
    actions = samples.column("actions").combine_chunks() if samples.num_rows else pa.array([], pa.list_(pa.int8(), 4))
    has_label = actions.is_valid().to_numpy(zero_copy_only=False)
    flat_all = np.full((len(actions), 4), -1, np.int16)
    if len(actions):
        values = actions.flatten().to_numpy(zero_copy_only=False).astype(np.int16)
        flat_all[has_label] = values.reshape(-1, 4) if len(values) == 4 * has_label.sum() else \
            np.asarray(actions.filter(actions.is_valid()).flatten()).reshape(-1, 4)
    per_task = {}
    tasks = sorted(set(pc.unique(samples.column("task")).to_pylist()) | set(pc.unique(episodes.column("task")).to_pylist()))
    for task in tasks:
        sel = pc.equal(samples.column("task"), task).to_numpy(zero_copy_only=False) if samples.num_rows else \
            np.zeros(0, bool)
        lab = flat_all[sel & has_label]
        flat, first = lab.reshape(-1), lab[:, 0] if len(lab) else np.zeros(0, int)
        ep = episodes.filter(pc.equal(episodes.column("task"), task))
        esel_count = ep.num_rows
        path = ep.column("path_length").to_numpy()
        geo = ep.column("geodesic_distance").to_numpy()
        frames = ep.column("num_frames").to_numpy().astype(float)
        q = {"SR": float(np.mean(ep.column("success").to_numpy(zero_copy_only=False))) if ep.num_rows else 0.0,
             "SPL": float(np.mean(ep.column("spl").to_numpy())) if ep.num_rows else 0.0,
             "path_over_geodesic": float(np.mean(path[geo > 0] / geo[geo > 0])) if (geo > 0).any() else None}
        if task in TASKS:  # a dataset may hold a task this process has not registered
            q |= TASKS[task].stats_extras([json.loads(m) for m in ep.column("metrics").to_pylist()])
        per_task[task] = {
            "samples": int(sel.sum()), "episodes": int(esel_count),
            "video_hist": np.histogram(video[sel], VIDEO_BINS)[0].tolist(),
            "video_mean": float(video[sel].mean()) if sel.any() else 0.0,
            "episode_frames_mean": float(frames.mean()) if len(frames) else 0.0,
            "path_length_mean": float(path.mean()) if len(path) else 0.0,
            "labels": {TOKENS[a]: int((flat == a).sum()) for a in range(4)},
            "first_label": {TOKENS[a]: int((first == a).sum()) for a in range(4)},
            "expert": q,
        }
    out["tasks"] = per_task
    out["navid_balance"] = NAVID_BALANCE
    texts = instructions.column("text").to_pylist()
    srcs = instructions.column("source").to_pylist()
    original = [t for t, s in zip(texts, srcs) if s == "generated"]
    out["language"] = {"original": language(original)}
    augmented = [t for t, s in zip(texts, srcs) if s.startswith("augmented:")]
    if augmented:  # the corpus a trainer sees with the variants: originals and variants together
        out["language"]["augmented"] = language(original + augmented)
    lowlevel = [t for t, s in zip(texts, srcs) if s == "lowlevel"]
    if lowlevel:
        out["language"]["lowlevel"] = language(lowlevel)
    out["runs"] = _runs(Path(root))
    return out


def _runs(root: Path) -> list[dict]:
    try:
        m = json.loads(layout.dataset_manifest(root).read_text())
    except (OSError, ValueError):
        return []
    return [{"config_hash": r.get("config_hash", "")[:8], "task": r.get("config", {}).get("task"),
             "source": r.get("config", {}).get("source"), "eval": r.get("eval")} for r in m.get("runs", [])]


def render_table(s: dict) -> str:
    lines = [f"{s['root']}: {s['shards']} shards, {s['bytes'] / 1e6:.1f} MB, {s['episodes']} episodes, "
             f"{s['samples']} samples, {s['scenes']} scenes", "",
             f"{'task':<10} {'source':<10} {'split':<6} {'samples':>9}"]
    for row in s["mix"]:
        lines.append(f"{row['task']:<10} {row['source']:<10} {row['split']:<6} {row['samples']:>9}")
    lines += ["", f"{'task':<10} {'episodes':>8} {'video':>6} {'ep.len':>6} {'SR':>5} {'SPL':>5} {'path/geo':>8}  "
                  f"labels f:l:r:s (NaVid 3.5:2:2:1.5)"]
    for task, t in s["tasks"].items():
        lab = t["labels"]
        total = max(sum(lab.values()), 1)
        ratio = ":".join(f"{10 * lab[k] / total:.1f}" for k in ("forward", "left", "right", "stop"))
        q = t["expert"]
        pg = f"{q['path_over_geodesic']:.2f}" if q.get("path_over_geodesic") else "-"
        extra = f"  FR {q['FR']:.2f} collisions {q['robot_collisions']}" if "FR" in q else ""
        lines.append(f"{task:<10} {t['episodes']:>8} {t['video_mean']:>6.1f} {t['episode_frames_mean']:>6.1f} "
                     f"{q['SR']:>5.2f} {q['SPL']:>5.2f} {pg:>8}  {ratio}{extra}")
    if s.get("runs"):
        lines += ["", "runs (dataset manifest): " + "; ".join(
            f"{r['task']}/{r['source']} {r['config_hash']}" + (f" eval {r['eval']}" if r.get("eval") else "")
            for r in s["runs"])]
    for name, lang in s["language"].items():
        top = ", ".join(w for w, _ in lang["top_words"][:12])
        lines += ["", f"language ({name}): {lang['instructions']} instructions, vocabulary {lang['vocabulary']}, "
                      f"unique {lang['unique_ratio']:.2f}, distinct-1 {lang['distinct_1']:.3f}, "
                      f"distinct-2 {lang['distinct_2']:.3f}, bigrams {lang['distinct_2grams']}",
                  f"  top words: {top}"]
    return "\n".join(lines)


def write_plots(s: dict, out: Path) -> list[Path]:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise StoreError("plots need matplotlib: pip install 'datagen[plots]'") from None
    out.mkdir(parents=True, exist_ok=True)
    paths = []

    def save(fig, name):
        fig.tight_layout()
        path = out / name
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)

    fig, ax = plt.subplots(figsize=(7, 4))
    labels = [f"{r['task']}/{r['source']}/{r['split']}" for r in s["mix"]]
    ax.barh(labels, [r["samples"] for r in s["mix"]], color="#4C72B0")
    ax.set_xlabel("samples")
    ax.set_title("Sample mix (task / source / split)")
    save(fig, "sample_mix.png")

    fig, ax = plt.subplots(figsize=(7, 4))
    centers = np.arange(len(VIDEO_BINS) - 1)
    width = 0.8 / max(len(s["tasks"]), 1)
    for k, (task, t) in enumerate(s["tasks"].items()):
        ax.bar(centers + k * width, t["video_hist"], width, label=task)
    ax.set_xticks(centers + 0.4 - width / 2, [f"{a}-{b - 1}" for a, b in zip(VIDEO_BINS, VIDEO_BINS[1:])], rotation=30)
    ax.set_xlabel("frames per sample (video length)")
    ax.set_ylabel("samples")
    ax.set_title("Video length per task")
    ax.legend()
    save(fig, "video_length.png")

    fig, ax = plt.subplots(figsize=(7, 4))
    names = ["forward", "left", "right", "stop"]
    rows = {task: t["labels"] for task, t in s["tasks"].items()}
    rows["NaVid target"] = {k: v for k, v in NAVID_BALANCE.items()}
    width = 0.8 / len(rows)
    for k, (name, lab) in enumerate(rows.items()):
        total = max(sum(lab.values()), 1e-9)
        ax.bar(np.arange(4) + k * width, [lab[n] / total for n in names], width, label=name)
    ax.set_xticks(np.arange(4) + 0.4 - width / 2, names)
    ax.set_ylabel("share of label actions")
    ax.set_title("Action balance of the labels")
    ax.legend()
    save(fig, "action_balance.png")

    lang = s["language"].get("augmented") or s["language"]["original"]
    fig, ax = plt.subplots(figsize=(7, 6))
    words = lang["top_words"][:30][::-1]
    ax.barh([w for w, _ in words], [c for _, c in words], color="#55A868")
    ax.set_xlabel("occurrences")
    ax.set_title("Top 30 words of the instructions (stop words out)")
    save(fig, "top_words.png")
    return paths


def write_markdown(s: dict, path: Path, plots: list[Path]) -> None:
    lines = [f"# datagen stats: {s['root']}", "", "```", render_table(s), "```", ""]
    for p in plots:
        rel = p.resolve().relative_to(path.parent.resolve()) if p.resolve().is_relative_to(path.parent.resolve()) else p
        lines.append(f"![{p.stem}]({rel})")
    path.write_text("\n".join(lines) + "\n")
