from taxpolicy import cli, demo_geometry


def test_demo_recovers_transform_and_keyframes():
    r = demo_geometry.run(seed=3, n_points=256)
    assert r.sampled == 256
    # FPS alone would take every floating outlier (they are the farthest points); the outlier stage
    # drops those without a neighbour within 0.1 m.
    assert r.outliers_sampled < r.outliers == 20
    assert r.rotation_error_deg < 1e-3
    assert r.translation_error_mm < 1e-3
    # stop at the grasp pose, gripper change, stop after the lift, final frame (checked against a
    # Python port of RLBench's keypoint_discovery)
    assert r.keyframes == [20, 23, 40, 42]


def test_demo_is_deterministic_per_seed():
    assert demo_geometry.run(seed=5, n_points=128) == demo_geometry.run(seed=5, n_points=128)


def test_cli_runs_and_reports(capsys):
    assert cli.main(["geometry-demo", "--seed", "1", "--points", "128"]) == 0
    out = capsys.readouterr().out
    assert "keyframes" in out and "rotation error" in out
