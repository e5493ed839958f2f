"""pytax robot and simulator bindings: FK against a numpy URDF chain, IK, Env determinism and
errors, experts, demos -> MCAP -> read_episode -> keyframe_samples, and the gymnasium wrapper."""

import numpy as np
import pytest

import pytax

# Franka Emika Panda joint origins (xyz, rpy) from franka_description, then the flange, the hand
# at -pi/4 and the TCP 0.1034 m along the hand z axis.
JOINTS = [
    ((0, 0, 0.333), (0, 0, 0)),
    ((0, 0, 0), (-np.pi / 2, 0, 0)),
    ((0, -0.316, 0), (np.pi / 2, 0, 0)),
    ((0.0825, 0, 0), (np.pi / 2, 0, 0)),
    ((-0.0825, 0.384, 0), (-np.pi / 2, 0, 0)),
    ((0, 0, 0), (np.pi / 2, 0, 0)),
    ((0.088, 0, 0), (np.pi / 2, 0, 0)),
]


def rpy(r, p, y):
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def tf(xyz, rot):
    t = np.eye(4)
    t[:3, :3], t[:3, 3] = rot, xyz
    return t


def numpy_fk(q):
    t = np.eye(4)
    for (xyz, r), qi in zip(JOINTS, q, strict=True):
        t = t @ tf(xyz, rpy(*r)) @ tf((0, 0, 0), rpy(0, 0, qi))
    t = t @ tf((0, 0, 0.107), np.eye(3)) @ tf((0, 0, 0), rpy(0, 0, -np.pi / 4))
    return t @ tf((0, 0, 0.1034), np.eye(3))


def test_fk_matches_the_urdf_chain_in_numpy():
    panda = pytax.Panda()
    rng = np.random.default_rng(0)
    lim = panda.joint_limits
    assert lim.shape == (7, 2) and np.all(lim[:, 0] < lim[:, 1])
    for _ in range(20):
        q = rng.uniform(lim[:, 0], lim[:, 1])
        np.testing.assert_allclose(panda.fk(q), numpy_fk(q), atol=1e-12)
    np.testing.assert_allclose(
        panda.fk_link(np.zeros(7), "panda_hand_tcp"), numpy_fk(np.zeros(7)), atol=1e-12
    )


def test_ik_round_trip_and_unreachable():
    panda = pytax.Panda()
    target = panda.fk(panda.home + 0.2)
    q = panda.ik(target, seed=3)
    assert q is not None
    np.testing.assert_allclose(panda.fk(q), target, atol=1e-3)
    far = np.eye(4)
    far[:3, 3] = [3.0, 0.0, 0.5]
    assert panda.ik(far) is None
    with pytest.raises(ValueError):
        panda.ik(np.full((4, 4), np.nan))
    with pytest.raises(ValueError, match="7 joint"):
        panda.fk(np.zeros(6))
    with pytest.raises(ValueError, match="unknown link"):
        panda.fk_link(np.zeros(7), "panda_link99")


def test_unknown_task_and_bad_actions():
    with pytest.raises(ValueError, match="unknown task"):
        pytax.Env("make_coffee")
    env = pytax.Env("reach_target", image_size=32)
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.step({"pose": np.full((4, 4), np.nan)})
    with pytest.raises(ValueError, match="pose"):
        env.step({"gripper_open": True})
    # An unreachable target is not an exception: the planner says why.
    far = np.eye(4)
    far[:3, 3] = [3.0, 0.0, 1.0]
    _, reward, terminated, _, info = env.step({"pose": far, "gripper_open": True})
    assert reward == 0.0 and not terminated and info["failure"] is not None
    assert issubclass(info["error"], pytax.PlanningError) and info["error"] is not pytax.PlanningError
    assert issubclass(pytax.PlanningError, pytax.SimulationError)
    assert issubclass(pytax.SimulationError, RuntimeError)


def test_env_reset_and_step_are_deterministic_per_seed():
    def rollout(seed):
        env = pytax.Env("pick_and_lift", image_size=32)
        obs, _ = env.reset(seed=seed)
        out = [obs["points"].copy(), obs["joint_positions"].copy()]
        for a in env.expert_actions()[:2]:
            obs, *_ = env.step(a)
            out += [obs["points"].copy(), obs["joint_positions"].copy()]
        return out

    a, b, c = rollout(4), rollout(4), rollout(5)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert not np.array_equal(a[0], c[0])


def test_expert_env_observation_and_labels():
    env = pytax.Env("pick_and_lift", image_size=48, images=True)
    obs, info = env.reset(seed=2)
    assert (
        obs["points"].dtype == np.float32 and obs["rgb"].dtype == np.uint8 and obs["labels"].dtype == np.int32
    )
    assert set(obs["images"]) == {"front", "left_shoulder", "right_shoulder", "overhead", "wrist"}
    assert obs["images"]["front"]["depth"].shape == (48, 48)
    names = env.label_names
    assert "pick_and_lift_target" in names.values() and "panda_hand" in names.values()
    assert [p["name"] for p in env.phases] == ["pregrasp", "grasp", "lift", "final"]
    assert [p["symmetry"] for p in env.phases] == [4, 4, 2, 2]
    for a in env.expert_actions():
        obs, reward, terminated, truncated, info = env.step(a)
    assert terminated and reward == 1.0 and info["success"]


def test_demo_mcap_read_episode_keyframe_samples_round_trip(tmp_path):
    paths = pytax.generate_demos("pick_and_lift", 2, seed=10, out_dir=str(tmp_path), image_size=32, jobs=1)
    assert len(paths) == 2
    ep = pytax.read_episode(paths[0])
    assert ep.success and ep.task == "pick_and_lift" and ep.seed == 10
    assert len(ep.keyframes) == 4
    samples = pytax.keyframe_samples(ep)
    assert [s["phase"] for s in samples] == ["pregrasp", "grasp", "lift", "final"]
    assert [s["symmetry"] for s in samples] == [p["symmetry"] for p in ep.phases] == [4, 4, 2, 2]
    target = [k for k, v in ep.label_names.items() if v == "pick_and_lift_target"][0]
    assert target not in samples[0]["action_labels"] and target in samples[2]["action_labels"]
    for s in samples:
        np.testing.assert_allclose(s["T_star"], s["T_next"] @ np.linalg.inv(s["T_action"]), atol=1e-9)
    # The in-memory expert equals the logged one.
    mem = pytax.run_expert("pick_and_lift", 10, image_size=32)
    np.testing.assert_array_equal(mem.joint_positions, ep.joint_positions)


def test_gymnasium_wrapper_passes_the_env_checker():
    gymnasium = pytest.importorskip("gymnasium")
    from gymnasium.utils.env_checker import check_env

    import pytax.gym

    env = pytax.gym.make("reach_target", image_size=32, n_points=256)
    assert isinstance(env, gymnasium.Env)
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=1)
    assert obs["points"].shape == (256, 3)


def test_planner_heuristics_are_switchable():
    # A top-down goal 5 cm inside the table: every IK solution collides, so the planner perturbs.
    far = np.eye(4)
    far[:3, :3] = np.diag([1.0, -1.0, -1.0])
    far[:3, 3] = [0.3, 0.0, 0.70]
    on = pytax.Env("reach_target", image_size=16)
    on.reset(seed=0)
    *_, info_on = on.step({"pose": far})
    off = pytax.Env("reach_target", image_size=16, planner_perturbation_tries=0, planner_z_offset=0.0)
    off.reset(seed=0)
    *_, info_off = off.step({"pose": far})
    assert info_on["perturbation_tries"] == 10 and info_off["perturbation_tries"] == 0
    assert info_on["failure"] == info_off["failure"] == "all goal configurations are in collision"
    # The failure also comes typed.
    assert info_off["error"] is pytax.GoalInCollisionError
    assert info_off["failure_kind"] == pytax.GoalInCollisionError.kind == "goal_in_collision"
    with pytest.raises(ValueError, match="planner_z_offset"):
        pytax.Env("reach_target", planner_z_offset=-1.0)
