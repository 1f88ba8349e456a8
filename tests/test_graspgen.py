"""Sharded grasp generation: a killed run resumes from its completed shards without redoing them."""

import pytest

from tensorsyn.data import bundled_dataset_path, dataset_fingerprint, load_dataset, schema
from tensorsyn.sampling.generation import GenerationConfig, ShardStore, generate, merge_shards
from tensorsyn.sampling.keys import OBJECT_TYPE

TINY = dict(grasp_types=["tip_pinch", "tripod"], objects=["ball_medium"], per_cell=4, shard_size=2,
            prior=dict(epochs=5), execution=dict(close_time=0.1, shake_time=0.1, hold_time=0.2, timestep=0.004,
                                                  segment_time=0.1, nthread=1))


class Killed(Exception):
    pass


@pytest.fixture(scope="module")
def prior_data(shadow):
    return load_dataset(bundled_dataset_path(shadow.name), shadow)[0]


def _run(shadow, objs, physics, prior_data, out, **kw):
    return generate(shadow, objs, physics, GenerationConfig(**TINY), prior_data, out, seed=7, progress=False, **kw)


def test_resume_after_kill_matches_uninterrupted_run(tmp_path, shadow, thesis_objects, grasp_physics, prior_data, one_thread):
    full = tmp_path / "full"
    _run(shadow, thesis_objects, grasp_physics, prior_data, full)
    reference, _ = load_dataset(merge_shards(shadow, full, full / "dataset")[0], shadow)
    assert len(reference) == 8 and reference[schema.POSTURE].shape[-1] == shadow.n_joints
    assert reference[OBJECT_TYPE].shape[-1] == 1  # one-hot over the generation's objects

    out = tmp_path / "killed"
    calls = []

    def die_after_two(shard):
        calls.append(shard.name)
        if len(calls) == 2:
            raise Killed

    with pytest.raises(Killed):
        _run(shadow, thesis_objects, grasp_physics, prior_data, out, on_shard=die_after_two)
    store = ShardStore(out)
    assert store.done() == sorted(calls)
    # A kill during a shard write leaves at most a temp file, which is not a shard.
    (out / "shards" / ".x__y__00000.pt.123.tmp").write_bytes(b"partial")
    before = {n: store.path(n).stat().st_mtime_ns for n in store.done()}
    resumed = []
    stats = _run(shadow, thesis_objects, grasp_physics, prior_data, out, on_shard=lambda s: resumed.append(s.name))
    assert stats["shards_skipped"] == 2 and len(resumed) == 2 and not set(resumed) & set(calls)
    assert all(store.path(n).stat().st_mtime_ns == t for n, t in before.items())  # not redone
    merged, _ = load_dataset(merge_shards(shadow, out, out / "dataset")[0], shadow)
    assert dataset_fingerprint(merged) == dataset_fingerprint(reference)


def test_split_over_jobs_and_config_mismatch(tmp_path, shadow, thesis_objects, grasp_physics, prior_data, one_thread):
    out = tmp_path / "split"
    a = _run(shadow, thesis_objects, grasp_physics, prior_data, out, shard_index=0, num_shards=2)
    b = _run(shadow, thesis_objects, grasp_physics, prior_data, out, shard_index=1, num_shards=2)
    assert a["shards_this_job"] == b["shards_this_job"] == 2 and len(ShardStore(out).done()) == 4
    bad = GenerationConfig(**{**TINY, "per_cell": 6})
    with pytest.raises(ValueError, match="different generation config"):
        generate(shadow, thesis_objects, grasp_physics, bad, prior_data, out, seed=7, progress=False)
    with pytest.raises(ValueError, match="different generation config"):  # the prior's data changed
        _run(shadow, thesis_objects, grasp_physics, prior_data[1:], out)


def test_unknown_grasp_type_in_generation(tmp_path, shadow, thesis_objects, grasp_physics, prior_data):
    cfg = GenerationConfig(**{**TINY, "grasp_types": ["tripod", "pinch_of_salt"]})
    with pytest.raises(ValueError, match=r"unknown \['pinch_of_salt'\]"):
        generate(shadow, thesis_objects, grasp_physics, cfg, prior_data, tmp_path, seed=0, progress=False)
