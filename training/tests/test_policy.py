"""Policy: the live split is the training split, label kinds, oracle rollouts and the heuristic switches."""

import numpy as np
import pytest

import pytax
from taxpolicy.evaluate import eval_seeds, evaluate_checkpoint, wilson_ci
from taxpolicy.policy import (
    OraclePredictor,
    PhaseOraclePredictor,
    PolicyConfig,
    TaxPolicy,
    auxiliary_from_episode,
    classify,
    make_env,
    split_observation,
)

IMG = 32


@pytest.fixture(scope="module")
def episode():
    ep = pytax.run_expert("pick_and_lift", 3, image_size=IMG)
    assert ep.success
    return ep


def test_env_label_kinds_match_the_episode(episode):
    env = pytax.Env("pick_and_lift", image_size=IMG)
    env.reset(seed=3)
    assert env.labels == episode.labels
    assert env.label_kinds == episode.label_kinds == {d["id"]: d["kind"] for d in episode.labels}
    kinds = {episode.label_names[i]: k for i, k in episode.label_kinds.items()}
    assert kinds["panda_link6"] == "robot_arm" and kinds["panda_link7"] == "gripper"
    assert kinds["table"] == "background" and kinds["pick_and_lift_target"] == "object"


def test_obs_reports_what_the_fingers_closed_on():
    # Open at home; closed on the cube after pick_and_lift's grasp; closed on nothing after
    # push_button's first keyframe, which closes the empty gripper. Measured (the sim is
    # deterministic): 0.04 / 0.04 m at home, 51.9 mm summed on the cube (bounds 10-80 mm, 5x and
    # 1.5x away), 1.2e-7 m on nothing (bound 2 mm).
    env = pytax.Env("pick_and_lift", image_size=IMG)
    obs, _ = env.reset(seed=3)
    np.testing.assert_allclose(obs["finger_positions"], [0.04, 0.04], atol=1e-3)
    for action in env.expert_actions()[:2]:
        obs, *_ = env.step(action)
    assert obs["finger_positions"].shape == (2,) and 0.01 < obs["finger_positions"].sum() < 0.08
    env = pytax.Env("push_button", image_size=IMG)
    env.reset(seed=3)
    obs, *_ = env.step(env.expert_actions()[0])
    assert not obs["gripper_open"] and obs["finger_positions"].sum() < 0.002


def test_step_reports_an_arm_stopped_by_contact():
    env = pytax.Env("reach_target", image_size=16, action_repeats=0)
    env.reset(seed=0)
    pose = np.array(env.episode(images=False).gripper_pose[0])
    free = dict(pose=pose.copy(), gripper_open=False, ignore_collisions=True)
    free["pose"][2, 3] -= 0.2
    _, _, _, _, info = env.step(free)
    # Deterministic sim; measured 1.3e-4 rad free, 0.238 rad and 34.9 mm pressed (margins 16x, 4.8x, 3.5x).
    assert not info["stalled"] and info["stall_rad"] < 0.002
    # 2 cm below the table top, collisions ignored: the fingers stop on the table.
    pressed = dict(free, pose=pose.copy())
    pressed["pose"][2, 3] = 0.752 - 0.02
    _, _, _, _, info = env.step(pressed)
    assert info["stalled"] and info["stall_rad"] > 0.05 and info["final_error_m"] > 0.01


@pytest.mark.parametrize("gripper_only", [False, True])
def test_live_split_equals_keyframe_samples(episode, gripper_only):
    samples = pytax.keyframe_samples(episode, gripper_only=gripper_only)
    assert len(samples) == len(episode.phases)
    assert any(p["action_objects"] for p in episode.phases)
    kinds = episode.label_kinds
    for s, full in zip(samples, pytax.keyframe_samples(episode), strict=True):
        k = s["phase_index"]
        obs = episode.observation(s["start_frame"])
        split = split_observation(obs, episode.labels, k, episode.phases[k]["action_objects"], gripper_only)
        for key in ("points", "rgb", "labels"):
            for side in ("action", "anchor"):
                np.testing.assert_array_equal(split[f"{side}_{key}"], s[f"{side}_{key}"])
        action_kinds = {kinds[int(i)] for i in np.unique(s["action_labels"])}
        objects = episode.phases[k]["action_objects"]
        assert action_kinds == ({"gripper"} if gripper_only or not objects else {"gripper", "object"})
        np.testing.assert_array_equal(s["T_star"], full["T_star"])


def test_split_errors_are_value_errors(episode):
    labels = np.asarray(episode.observation(0)["labels"])
    no_gripper = [d for d in episode.labels if d["kind"] != "gripper"]
    with pytest.raises(ValueError, match="no gripper labels"):
        pytax.split_action_anchor(labels, no_gripper, 0, [])
    with pytest.raises(ValueError, match="unknown label kind"):
        pytax.split_action_anchor(labels, [{**episode.labels[0], "kind": "arm"}], 0, [])
    with pytest.raises(ValueError, match='needs "kind"'):
        pytax.split_action_anchor(labels, [{"id": 0, "name": "x"}], 0, [])
    with pytest.raises(ValueError, match="no label named"):
        pytax.split_action_anchor(labels, episode.labels, 0, ["no_such_body"])
    table = [d["id"] for d in episode.labels if d["kind"] == "background"]
    with pytest.raises(ValueError, match="action cloud is empty"):
        pytax.split_action_anchor(np.full(5, table[0], np.int32), episode.labels, 1, [])


def test_failures_are_classified_by_type():
    assert classify({"error": pytax.OutsideWorkspaceError}) == "prediction_outside_workspace"
    assert classify({"error": pytax.UnreachableError}) == "motion_planning_failure"


def test_auxiliary_from_a_demo(episode):
    assert auxiliary_from_episode(episode) == [(True, False), (False, False), (False, True), (False, True)]


@pytest.mark.parametrize("task", ["reach_target", "pick_and_lift"])
def test_oracle_expert_keyframes_succeed_through_the_policy(task):
    cfg = PolicyConfig(image_size=IMG)
    env = make_env(task, cfg)
    policy = TaxPolicy(OraclePredictor(len(env.phases)), cfg)
    for seed in eval_seeds(3):
        r = policy.rollout(env, seed)
        assert r.success, r
        assert r.phases_completed == len(env.phases) and r.failure_reason is None


def test_action_repeat_and_camera_switches():
    calls = []

    def factory(task, **kw):
        calls.append(kw)

    make_env("reach_target", PolicyConfig(), env_factory=factory)
    make_env("reach_target", PolicyConfig(action_repeat=False, wrist_camera=False), env_factory=factory)
    assert calls[0]["action_repeats"] == 10 and "wrist" in calls[0]["cameras"]
    assert calls[1]["action_repeats"] == 0 and "wrist" not in calls[1]["cameras"]
    # The planner's own heuristics follow the policy switches.
    make_env("reach_target", PolicyConfig(jitter=False, planner_z_offset=0.0), env_factory=factory)
    assert calls[0]["planner_perturbation_tries"] is None and calls[0]["planner_z_offset"] == 0.1
    assert calls[2]["planner_perturbation_tries"] == 0 and calls[2]["planner_z_offset"] == 0.0


class FarPredictor:
    """Always predicts a TCP pose 3 m away (unreachable)."""

    n_phases, use_rgb = 1, False

    def __call__(self, clouds, phase_index, obs):
        t = np.eye(4)
        t[:3, 3] = [3.0, 3.0, 3.0]
        return t


class CountingEnv:
    def __init__(self, env):
        self.env, self.poses = env, []

    def __getattr__(self, name):
        return getattr(self.env, name)

    def step(self, action):
        self.poses.append(np.array(action["pose"]))
        return self.env.step(action)


@pytest.mark.parametrize("jitter", [False, True])
def test_jitter_switch_and_failure_reasons(jitter):
    cfg = PolicyConfig(image_size=IMG, max_attempts=4, jitter=jitter)
    env = CountingEnv(make_env("reach_target", cfg))
    r = TaxPolicy(FarPredictor(), cfg).rollout(env, eval_seeds(1)[0])
    assert not r.success and r.attempts == [4] and len(env.poses) == 4
    assert r.failure_phase_name == "reach" and r.failure_reason == "motion_planning_failure"
    assert len(r.attempt_failures) == 4
    moved = [not np.allclose(p, env.poses[0]) for p in env.poses[1:]]
    assert all(moved) if jitter else not any(moved)


class CountingFarPredictor(FarPredictor):
    def __init__(self):
        self.calls = 0

    def __call__(self, clouds, phase_index, obs):
        self.calls += 1
        return super().__call__(clouds, phase_index, obs)


def test_a_failed_attempt_that_moved_nothing_reuses_its_prediction():
    calls, poses = [], []
    for reuse in (True, False):
        cfg = PolicyConfig(image_size=IMG, max_attempts=5, reuse_unchanged_prediction=reuse)
        env = CountingEnv(make_env("reach_target", cfg))
        pred = CountingFarPredictor()
        r = TaxPolicy(pred, cfg).rollout(env, eval_seeds(1)[0])
        assert r.attempts == [5] and len(env.poses) == 5
        assert r.predictions == pred.calls
        calls.append(pred.calls)
        poses.append(np.stack(env.poses))
    # Every plan failed, so the arm never moved: one prediction serves all five attempts, and the
    # jittered targets are the ones re-predicting gives.
    assert calls == [1, 5]
    np.testing.assert_array_equal(poses[0], poses[1])


def test_oracle_phases_stand_in_for_the_model_on_those_phases_only():
    cfg = PolicyConfig(image_size=IMG, max_attempts=2)
    env = make_env("pick_and_lift", cfg)
    far = FarPredictor()
    far.n_phases = len(env.phases)
    seed = eval_seeds(1)[0]
    everything = TaxPolicy(PhaseOraclePredictor(far, range(far.n_phases)), cfg).rollout(env, seed)
    assert everything.success
    # The expert's pre-grasp is reached; the model's unreachable grasp then fails.
    first = TaxPolicy(PhaseOraclePredictor(far, [0]), cfg).rollout(env, seed)
    assert not first.success and first.phases_completed == 1 and first.failure_phase == 1
    assert first.failure_reason == "motion_planning_failure"
    with pytest.raises(ValueError, match="need a checkpoint"):
        evaluate_checkpoint("pick_and_lift", None, 1, oracle_phases=(0,), progress=False)


def test_no_retries_means_one_attempt():
    cfg = PolicyConfig(image_size=IMG, max_attempts=1)
    env = CountingEnv(make_env("reach_target", cfg))
    r = TaxPolicy(FarPredictor(), cfg).rollout(env, eval_seeds(1)[0])
    assert r.attempts == [1] and len(env.poses) == 1


def test_wilson_interval_and_seeds():
    lo, hi = wilson_ci(5, 10)
    assert abs(lo - 0.2366) < 1e-3 and abs(hi - 0.7634) < 1e-3
    assert wilson_ci(0, 10)[0] == 0.0 and abs(wilson_ci(0, 10)[1] - 0.2775) < 1e-3
    for n in (1, 7, 100, 200, 500):  # the bound holds p itself, never a rounding below it
        assert wilson_ci(n, n)[1] == 1.0 and wilson_ci(n, n)[0] < 1.0
    assert eval_seeds(3, 5) == [1_000_005, 1_000_006, 1_000_007]


def test_policy_flags_override_the_run_config():
    import argparse

    from taxpolicy.evaluate import add_policy_flags, policy_from_flags

    p = argparse.ArgumentParser()
    add_policy_flags(p)
    base = PolicyConfig()
    assert policy_from_flags(base, p.parse_args([])) == base
    c = policy_from_flags(
        base, p.parse_args(["--no-reuse-prediction", "--no-jitter", "--attempts", "3", "--regrasps", "0"])
    )
    assert not c.reuse_unchanged_prediction and not c.jitter and c.max_attempts == 3 and c.regrasps == 0
    assert base.reuse_unchanged_prediction and base.jitter  # the base is not changed


class SunkPlaceOracle(OraclePredictor):
    """The expert's waypoints, with the last phase's (the release) pushed ``depth`` m down."""

    def __init__(self, depth: float) -> None:
        super().__init__()
        self.depth = depth

    def __call__(self, clouds, phase_index, obs):
        t = super().__call__(clouds, phase_index, obs)
        if phase_index == self.n_phases - 1:
            t = t.copy()
            t[2, 3] -= self.depth
        return t


@pytest.mark.parametrize("raise_m", [0.0, 0.02])
def test_a_release_in_collision_is_retried_higher(raise_m):
    # put_knife's place, 5 cm into the board: every configuration of that goal is in collision.
    # Without the raise the same goal fails all four attempts; with 2 cm per failure the third
    # attempt (+4 cm, 1 cm into the board) still collides and the fourth (+6 cm) drops the knife
    # onto the board from 1 cm up.
    cfg = PolicyConfig(image_size=IMG, max_attempts=4, jitter=False, release_raise=raise_m)
    env = CountingEnv(make_env("put_knife_on_chopping_board", cfg))
    r = TaxPolicy(SunkPlaceOracle(0.05), cfg).rollout(env, eval_seeds(1)[0])
    place = env.poses[-r.attempts[-1] :]
    heights = np.array([p[2, 3] for p in place]) - place[0][2, 3]
    np.testing.assert_allclose(heights, raise_m * np.arange(len(place)), atol=1e-12)
    reasons = {f["detail"] for f in r.attempt_failures}
    assert reasons and all("in collision" in d for d in reasons)
    if raise_m == 0:
        assert not r.success and r.attempts[-1] == 4 and r.failure_phase_name == "place"
    else:
        assert r.success and r.attempts[-1] == 4


class MissedGraspOracle(OraclePredictor):
    """The expert's waypoints, with the first grasp moved ``back`` m along the approach axis: the
    fingertips close on the object's edge, outside the attach region, and lift nothing."""

    def __init__(self, back: float) -> None:
        super().__init__()
        self.back, self.missed = back, False

    def __call__(self, clouds, phase_index, obs):
        t = super().__call__(clouds, phase_index, obs)
        if phase_index == 1 and not self.missed:
            self.missed = True
            shift = np.eye(4)
            shift[2, 3] = -self.back
            t = self.poses[1] @ shift @ np.linalg.inv(np.asarray(obs["gripper_pose"], np.float64))
        return t


@pytest.mark.parametrize("regrasps", [0, 2])
def test_a_grasp_left_behind_is_started_over(regrasps):
    # put_money: a grasp 2 cm short pinches the stack's edge (5-6 mm between the fingers, a held
    # stack 10-73 mm) and the lift leaves it behind. After the lift the fingers read at most
    # 0.01 mm on such misses (seeds 0-3), at least 10 mm holding the stack (bound: 2 mm).
    cfg = PolicyConfig(image_size=IMG, regrasps=regrasps)
    env = CountingEnv(make_env("put_money_in_safe", cfg))
    seed = eval_seeds(1)[0]
    home = env.reset(seed=seed)[0]["gripper_pose"]
    r = TaxPolicy(MissedGraspOracle(0.02), cfg).rollout(env, seed)
    if regrasps == 0:
        assert not r.success and r.regrasps == 0 and r.failure_phase_name == "place"
        assert r.attempts == [1] * 5
        return
    # pregrasp, grasp, lift; open in place, home; pregrasp, grasp, lift, preplace, place.
    assert r.success and r.regrasps == 1 and r.attempts == [2, 2, 2, 1, 1] and len(env.poses) == 10
    # The hand opens where the lift left it, then goes home. Measured 0.11 mm from the lift target
    # (deterministic sim); the bound is the action repeat's 5 mm tolerance, 45x away.
    assert np.linalg.norm(env.poses[3][:3, 3] - env.poses[2][:3, 3]) < 0.005
    np.testing.assert_array_equal(env.poses[4], home)
