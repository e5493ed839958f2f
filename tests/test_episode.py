"""Episode MCAP logs through pytax: round trip, training samples, bad files, foreign readers."""

import numpy as np
import pytest

import pytax
from pytax import _native


@pytest.fixture
def episode():
    return _native._synthetic_episode(3)


@pytest.fixture
def written(tmp_path, episode):
    path = tmp_path / "ep.mcap"
    episode.write(path)
    return path


def test_write_read_round_trip_is_exact(episode, written):
    back = pytax.read_episode(str(written))
    assert (back.task, back.seed, back.variation, back.success) == (
        episode.task,
        episode.seed,
        episode.variation,
        episode.success,
    )
    assert len(back) == len(episode) == 12
    arrays = ["times", "joint_positions", "joint_velocities", "finger_positions"]
    arrays += ["gripper_open", "gripper_pose"]
    for name in arrays:
        a, b = getattr(episode, name), getattr(back, name)
        assert a.dtype == b.dtype and a.shape == b.shape
        np.testing.assert_array_equal(a, b)
    assert episode.joint_positions.shape == (12, 7)
    assert episode.gripper_pose.shape == (12, 4, 4)
    assert episode.gripper_open.dtype == np.bool_
    assert back.observed_frames == episode.observed_frames == [0, *episode.keyframes]
    assert back.keyframes == episode.keyframes
    assert back.keyframes_with(variant="pregrasp") == episode.keyframes_with(variant="pregrasp")
    assert back.label_names == episode.label_names and back.label_names[4] == "cube"
    assert back.phases == episode.phases and [p["name"] for p in back.phases] == ["grasp", "place"]
    assert [e["kind"] for e in back.events] == [e["kind"] for e in episode.events]
    for a, b in zip(episode.actions, back.actions, strict=True):
        assert a["frame"] == b["frame"] and a["gripper_open"] == b["gripper_open"]
        np.testing.assert_array_equal(a["pose"], b["pose"])
    for i in episode.observed_frames:
        oa, ob = episode.observation(i), back.observation(i)
        assert oa["points"].dtype == np.float32 and oa["points"].shape[1] == 3
        assert oa["rgb"].dtype == np.uint8 and oa["labels"].dtype == np.int32
        for k in ["points", "rgb", "labels"]:
            np.testing.assert_array_equal(oa[k], ob[k])
        img_a, img_b = oa["images"]["front"], ob["images"]["front"]
        assert img_a["rgb"].shape == (3, 4, 3) and img_a["depth"].dtype == np.float32
        for k in ["rgb", "depth", "labels", "intrinsics", "extrinsics"]:
            np.testing.assert_array_equal(img_a[k], img_b[k])
    assert "Episode(task=" in repr(back)


def test_observation_errors(episode):
    missing = next(i for i in range(len(episode)) if i not in episode.observed_frames)
    with pytest.raises(ValueError, match="no observation"):
        episode.observation(missing)
    with pytest.raises(IndexError):
        episode.observation(len(episode))


def test_keyframe_samples(written):
    ep = pytax.read_episode(written)
    samples = pytax.keyframe_samples(ep)
    assert [s["phase"] for s in samples] == ["grasp", "place"]
    # The synthetic task declares no symmetry and is no simulator task: none.
    assert [s["symmetry"] for s in samples] == [p["symmetry"] for p in ep.phases] == [1, 1]
    for s in samples:
        assert s["action_points"].shape[1] == 3 and s["action_points"].dtype == np.float32
        assert s["anchor_rgb"].dtype == np.uint8 and s["anchor_labels"].dtype == np.int32
        assert len(s["action_points"]) == len(s["action_rgb"]) == len(s["action_labels"]) > 0
        assert len(s["anchor_points"]) > 0
        for k in ["T_action", "T_next", "T_star"]:
            assert s[k].shape == (4, 4)
        np.testing.assert_allclose(s["T_star"], s["T_next"] @ np.linalg.inv(s["T_action"]), atol=1e-12)
        np.testing.assert_array_equal(s["T_action"], ep.gripper_pose[s["start_frame"]])
        np.testing.assert_array_equal(s["T_next"], ep.gripper_pose[s["key_frame"]])
    # phase 0's action is the gripper only; phase 1 carries the cube
    assert set(samples[0]["action_labels"]) == {3}
    assert set(samples[1]["action_labels"]) == {3, 4}
    teleported = pytax.keyframe_samples(ep, teleport=True)
    moved = teleported[0]["action_points"].astype(np.float64)
    pts = samples[0]["action_points"].astype(np.float64)
    T = samples[0]["T_star"]
    np.testing.assert_allclose(moved, pts @ T[:3, :3].T + T[:3, 3], atol=1e-5)
    with pytest.raises(ValueError, match="variant"):
        pytax.keyframe_samples(ep, variant="bogus")


def test_summary(written, episode):
    s = pytax.episode_summary(written)
    assert s["task"] == "synthetic_pick" and s["seed"] == 3 and s["success"] is True
    assert s["frames"] == 12 and s["keyframes"] == episode.keyframes
    assert s["bytes"] == written.stat().st_size
    schemas = {topic: schema for topic, schema, _ in s["channels"]}
    assert schemas["/points"] == "foxglove.PointCloud"
    counts = {topic: n for topic, _, n in s["channels"]}
    assert counts["/taxsim/frame"] == 12


def test_write_options(tmp_path, episode):
    light = tmp_path / "light.mcap"
    episode.write(light, observations="none")
    back = pytax.read_episode(light)
    assert back.observed_frames == []
    np.testing.assert_array_equal(back.joint_positions, episode.joint_positions)
    with pytest.raises(ValueError, match="observations"):
        episode.write(tmp_path / "x.mcap", observations="sometimes")


def test_bad_files_raise(tmp_path, written):
    data = written.read_bytes()
    cases = {
        "truncated.mcap": data[: len(data) // 2],
        "tail_cut.mcap": data[:-5],
        "random.mcap": np.random.default_rng(0).integers(0, 256, 5000, dtype=np.uint8).tobytes(),
        "empty.mcap": b"",
    }
    corrupted = bytearray(data)
    corrupted[len(data) // 3] ^= 0xFF
    corrupted[len(data) // 3 + 1] ^= 0xFF
    cases["corrupted.mcap"] = bytes(corrupted)
    for name, content in cases.items():
        p = tmp_path / name
        p.write_bytes(content)
        with pytest.raises(ValueError) as err:
            pytax.read_episode(p)
        assert len(str(err.value)) > 10, name
    with pytest.raises(ValueError):
        pytax.episode_summary(tmp_path / "random.mcap")
    with pytest.raises(FileNotFoundError):
        pytax.read_episode(tmp_path / "missing.mcap")
    with pytest.raises(FileNotFoundError):
        pytax.episode_summary(tmp_path / "missing.mcap")


def test_mcap_package_reads_our_files(written):
    mcap_reader = pytest.importorskip("mcap.reader")
    with open(written, "rb") as f:
        reader = mcap_reader.make_reader(f)
        summary = reader.get_summary()
        schema_names = {s.name for s in summary.schemas.values()}
        topics = {c.topic for c in summary.channels.values()}
        counts = {}
        for _schema, channel, _message in reader.iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    for name in [
        "foxglove.PointCloud",
        "foxglove.FrameTransforms",
        "foxglove.RawImage",
        "foxglove.CameraCalibration",
        "foxglove.SceneUpdate",
        "foxglove.PoseInFrame",
    ]:
        assert name in schema_names
    assert {"/tf", "/points", "/joint_states", "/events", "/scene", "/camera/front/rgb"} <= topics
    assert counts["/taxsim/frame"] == 12
    assert metadata["taxsim.episode"]["task"] == "synthetic_pick"


def test_foxglove_messages_decode(written):
    pytest.importorskip("mcap_protobuf.decoder")
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    with open(written, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        clouds = [m for _, _, _, m in reader.iter_decoded_messages(topics=["/points"])]
    assert clouds
    fields = {f.name: f.offset for f in clouds[0].fields}
    assert fields == {"x": 0, "y": 4, "z": 8, "red": 12, "green": 13, "blue": 14, "label": 16}
    assert clouds[0].point_stride == 20


def test_recorded_keyframes_are_the_source_and_other_rules_need_their_frames():
    ep = pytax.run_expert("pick_and_lift", 3, image_size=32)
    recorded = [e["frame"] for e in ep.events if e["kind"] == "keyframe"]
    assert ep.keyframes == recorded == ep.keyframes_with()
    assert ep.observed_frames == [0, *recorded]
    stored = pytax.keyframe_samples(ep)
    again = pytax.keyframe_samples(ep, recompute=True)
    assert [(s["start_frame"], s["key_frame"]) for s in stored] == [
        (s["start_frame"], s["key_frame"]) for s in again
    ]
    # The pregrasp rule starts a phase at the frame before a gripper change, which the recorder
    # never rendered: a clear error, not samples cut from other frames.
    assert ep.keyframes_with(variant="pregrasp") != recorded
    with pytest.raises(ValueError, match="has no observation; the episode has observations at frames"):
        pytax.keyframe_samples(ep, variant="pregrasp")
