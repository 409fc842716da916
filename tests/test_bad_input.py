"""Bad input, fuzzed (hypothesis, through the CLI's entry point in-process): flag values,
recipes, scene annotations, policy-server answers. Every one is a one-line error with exit
code 2 (or a clean answer), never a traceback."""

from __future__ import annotations

import contextlib
import io
import json
import tempfile
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from datagen import cli
from datagen.tasks import TASKS
from tests.helpers import LoopbackServer

DATA = Path(__file__).parent / "data"
MANIFESTS = Path(__file__).resolve().parents[1] / "manifests"
FUZZ = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _run(argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = cli.main(argv)
    return code, err.getvalue()


def _one_line_error(argv: list[str]) -> None:
    code, err = _run(argv)
    assert code == 2, (argv, code, err)
    assert err.startswith("datagen: error: ") and err.count("\n") == 1 and "Traceback" not in err, err


not_an_int = st.text(max_size=12).filter(lambda t: not t.strip().lstrip("+-").isdigit())
BOUNDED = {"--shards": 10**6, "--episodes-per-shard": 10**5, "--max-steps": 10**5, "--width": 4096,
           "--height": 4096, "--workers": 1024, "--episodes-per-scene": 10**5}


@FUZZ
@given(flag=st.sampled_from(sorted(BOUNDED)), value=st.one_of(
    st.integers(max_value=0).map(str), st.integers(min_value=10**7, max_value=10**30).map(str), not_an_int,
    st.floats(allow_nan=True).map(repr)))
def test_rollout_flag_values(flag, value):
    with tempfile.TemporaryDirectory() as d:
        _one_line_error(["rollout", "--out", d, "--quiet", flag, value])


@FUZZ
@given(task=st.text(max_size=12).filter(lambda t: t not in TASKS and not t.startswith("-")))
def test_unknown_tasks(task):
    with tempfile.TemporaryDirectory() as d:
        _one_line_error(["rollout", "--out", d, "--quiet", "--task", task])


@FUZZ
@given(flag=st.sampled_from(["--lowlevel-share", "--scale"]), value=st.one_of(
    st.floats(max_value=-1e-9).map(repr), st.floats(min_value=1001).map(repr), not_an_int.filter(
        lambda t: not _is_float(t))))
def test_rollout_float_values(flag, value):
    with tempfile.TemporaryDirectory() as d:
        extra = ["--recipe", str(MANIFESTS / "smoke.toml"), "--dry-run"] if flag == "--scale" else []
        _one_line_error(["rollout", "--out", d, "--quiet", flag, value, *extra])


def _is_float(t: str) -> bool:
    try:
        float(t)
        return True
    except ValueError:
        return False


_toml_value = st.one_of(st.integers(min_value=-10**6, max_value=10**6), st.booleans(),
                        st.text(max_size=8), st.lists(st.integers(-5, 5), max_size=3),
                        st.floats(allow_nan=False, allow_infinity=False, min_value=-1e6, max_value=1e6))


@FUZZ
@given(key=st.sampled_from(["width", "seed", "vln_gt_samples", "radius_m", "dagger_policy", "bogus_key",
                            "episodes_per_shard", "follow_mean_frames", "split", "max_steps"]), value=_toml_value)
def test_recipes(key, value):
    base = [ln for ln in (MANIFESTS / "smoke.toml").read_text().splitlines() if not ln.startswith(f"{key} =")]
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "r.toml"
        path.write_text("\n".join(base + [f"{key} = {json.dumps(value)}"]) + "\n")
        code, err = _run(["rollout", "--recipe", str(path), "--dry-run", "--out", d])
        assert code in (0, 2) and "Traceback" not in err
        if code == 2:
            assert err.startswith("datagen: error: ") and err.count("\n") == 1


_json = st.recursive(st.one_of(st.none(), st.booleans(), st.integers(-10, 10), st.floats(-10, 10), st.text(max_size=6)),
                     lambda inner: st.one_of(st.lists(inner, max_size=4),
                                             st.dictionaries(st.text(max_size=8), inner, max_size=4)), max_leaves=12)
_rooms = st.fixed_dictionaries({"rooms": _json, "objects": _json})
_objects = st.fixed_dictionaries({
    "rooms": st.just([{"id": "studio", "type": "bedroom", "polygon": [[0, 0], [4, 0], [4, 3], [0, 3]]}]),
    "objects": st.lists(st.dictionaries(st.sampled_from(["id", "category", "color", "body", "position", "size"]),
                                        _json, max_size=6), max_size=3)})


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(annotation=st.one_of(_json, _rooms, _objects))
def test_scene_annotations(annotation):
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "a.json"
        path.write_text(json.dumps(annotation))
        code, err = _run(["scenes", "--scene", str(DATA / "studio.xml"), "--annotation", str(path), "--out", d,
                          "--views", "0", "--width", "32", "--height", "32"])
        assert code in (0, 2) and "Traceback" not in err
        if code == 2:
            assert err.startswith("datagen: error: ") and err.count("\n") == 1


def test_policy_server_answers_fuzzed():
    """Whatever a server sends back, the client returns valid actions or a PolicyError."""
    import numpy as np

    from datagen.policies import EpisodeInfo, PolicyError
    from datagen.policies import remote

    answers = []
    server = LoopbackServer(lambda path, body: (200, answers[-1] if path.endswith("/act") else b"{}", {}))
    remote.BACKOFF_S, backoff = 0.0, remote.BACKOFF_S
    frame = np.zeros((16, 16, 3), np.uint8)

    @settings(max_examples=60, deadline=None)
    @given(body=st.one_of(_json.map(lambda v: json.dumps(v).encode()),
                          st.fixed_dictionaries({"actions": _json}).map(lambda v: json.dumps(v).encode()),
                          st.binary(max_size=20)))
    def check(body):
        answers.append(body)
        policy = remote.RemotePolicy(server.base, timeout_s=2.0)
        policy.reset(EpisodeInfo("e", "vln", "go"))
        try:
            out = policy.act(frame, "go")
        except PolicyError as e:
            assert str(e) and "\n" not in str(e)
        else:
            assert 1 <= len(out) <= 4 and all(a in (0, 1, 2, 3) for a in out)

    try:
        check()
    finally:
        remote.BACKOFF_S = backoff
        server.close()
