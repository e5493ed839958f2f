use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use taxpose_core::farthest_point_sample;

/// Largest distance from any point to its nearest sample.
fn covering_radius(points: &[[f32; 3]], samples: &[usize]) -> f32 {
    points
        .iter()
        .map(|p| {
            samples
                .iter()
                .map(|&s| {
                    let q = points[s];
                    ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
                })
                .fold(f32::INFINITY, f32::min)
        })
        .fold(0.0, f32::max)
}

#[test]
fn fps_covers_better_than_random_sampling() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    // A table plane plus a dense cluster: random sampling over-samples the cluster.
    let mut pts: Vec<[f32; 3]> = (0..4000)
        .map(|_| {
            [
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.4..0.4),
                0.0,
            ]
        })
        .collect();
    pts.extend((0..4000).map(|_| {
        [
            rng.random_range(0.0..0.05),
            rng.random_range(0.0..0.05),
            rng.random_range(0.0..0.05),
        ]
    }));
    let fps = farthest_point_sample(&pts, 128, 1).unwrap();
    let fps_r = covering_radius(&pts, &fps);
    for trial in 0..5 {
        let mut r = ChaCha8Rng::seed_from_u64(100 + trial);
        let random: Vec<usize> = rand::seq::index::sample(&mut r, pts.len(), 128).into_vec();
        let rand_r = covering_radius(&pts, &random);
        assert!(fps_r < rand_r, "fps {fps_r} vs random {rand_r}");
    }
    // FPS's 2-approximation bound of the optimal covering radius implies no two samples are
    // closer than the final covering radius.
    for (a, &i) in fps.iter().enumerate() {
        for &j in &fps[a + 1..] {
            let (p, q) = (pts[i], pts[j]);
            let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
            assert!(
                d >= fps_r * 0.999,
                "samples {i} and {j} are {d} apart, radius {fps_r}"
            );
        }
    }
}
