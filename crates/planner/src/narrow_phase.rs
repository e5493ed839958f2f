//! Closed-form narrow-phase tests for the pairs that dominate the planner's checks
//! (capsule links against capsules and boxes), with parry as the general fallback.

use parry3d::math::{Pose, Vector};
use parry3d::query;
use parry3d::shape::SharedShape;

/// Squared distance between segments `p1q1` and `p2q2` (Ericson, Real-Time Collision
/// Detection 5.1.9). Capsule pairs dominate self-collision checks and parry routes them
/// through GJK.
pub(crate) fn segment_distance2(p1: Vector, q1: Vector, p2: Vector, q2: Vector) -> f32 {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, f) = (d1.dot(d1), d2.dot(d2), d2.dot(r));
    const EPS: f32 = 1e-12;
    let (s, t) = if a <= EPS && e <= EPS {
        (0.0, 0.0)
    } else if a <= EPS {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(r);
        if e <= EPS {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(d2);
            let denom = a * e - b * b;
            let mut s = if denom > EPS {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    let c1 = p1 + d1 * s;
    let c2 = p2 + d2 * t;
    (c1 - c2).length_squared()
}

#[inline]
pub(crate) fn hit(p1: &Pose, s1: &SharedShape, p2: &Pose, s2: &SharedShape) -> bool {
    // Capsule links against boxes (tables, shelves, the hand) are the most common
    // narrow-phase pair; an exact closed form beats parry's generic GJK path.
    if let (Some(c), Some(b)) = (s1.as_capsule(), s2.as_cuboid()) {
        return capsule_cuboid(p1, c, p2, b);
    }
    if let (Some(b), Some(c)) = (s1.as_cuboid(), s2.as_capsule()) {
        return capsule_cuboid(p2, c, p1, b);
    }
    query::intersection_test(p1, s1.as_ref(), p2, s2.as_ref())
        .map(|r| r.intersecting)
        .unwrap_or(true)
}

/// True when the shapes are closer than `margin` (`hit` for a zero margin).
pub(crate) fn within(
    p1: &Pose,
    s1: &SharedShape,
    p2: &Pose,
    s2: &SharedShape,
    margin: f32,
) -> bool {
    if margin <= 0.0 {
        return hit(p1, s1, p2, s2);
    }
    query::distance(p1, s1.as_ref(), p2, s2.as_ref())
        .map(|d| d.distance <= margin)
        .unwrap_or(true)
}

fn capsule_cuboid(
    pc: &Pose,
    cap: &parry3d::shape::Capsule,
    pb: &Pose,
    cub: &parry3d::shape::Cuboid,
) -> bool {
    let a = pb.inverse_transform_point(pc.transform_point(cap.segment.a));
    let b = pb.inverse_transform_point(pc.transform_point(cap.segment.b));
    segment_box_distance2(a, b, cub.half_extents) <= cap.radius * cap.radius
}

/// Squared distance between segment `p0p1` and the origin-centred box with half extents
/// `h`. The squared distance along the segment is a convex piecewise quadratic whose
/// pieces change where the segment crosses a slab plane; each piece is minimized in
/// closed form.
fn segment_box_distance2(p0: Vector, p1: Vector, h: Vector) -> f32 {
    let d = p1 - p0;
    let (p0a, da, ha) = (p0.to_array(), d.to_array(), h.to_array());
    let mut ts = [0.0f32; 8];
    ts[1] = 1.0;
    let mut n = 2;
    for ax in 0..3 {
        if da[ax].abs() > 1e-12 {
            for s in [-ha[ax], ha[ax]] {
                let t = (s - p0a[ax]) / da[ax];
                if t > 0.0 && t < 1.0 {
                    ts[n] = t;
                    n += 1;
                }
            }
        }
    }
    ts[..n].sort_unstable_by(f32::total_cmp);
    let mut best = f32::INFINITY;
    for k in 0..n - 1 {
        let (t0, t1) = (ts[k], ts[k + 1]);
        let tm = 0.5 * (t0 + t1);
        let (mut qa, mut qb, mut qc) = (0.0f32, 0.0f32, 0.0f32);
        for ax in 0..3 {
            let xm = p0a[ax] + tm * da[ax];
            let off = if xm > ha[ax] {
                p0a[ax] - ha[ax]
            } else if xm < -ha[ax] {
                p0a[ax] + ha[ax]
            } else {
                continue;
            };
            qa += da[ax] * da[ax];
            qb += 2.0 * da[ax] * off;
            qc += off * off;
        }
        let t = if qa > 1e-20 {
            (-qb / (2.0 * qa)).clamp(t0, t1)
        } else {
            t0
        };
        best = best.min((qa * t * t + qb * t + qc).max(0.0));
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_distance_matches_brute_force() {
        let mut rng = 12345u64;
        let mut r = || {
            rng = rng
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((rng >> 33) as f32 / (1u64 << 31) as f32) - 0.5
        };
        for _ in 0..500 {
            let v: [Vector; 4] = std::array::from_fn(|_| Vector::new(r(), r(), r()));
            let d = segment_distance2(v[0], v[1], v[2], v[3]);
            let mut best = f32::INFINITY;
            for i in 0..=100 {
                for j in 0..=100 {
                    let a = v[0].lerp(v[1], i as f32 / 100.0);
                    let b = v[2].lerp(v[3], j as f32 / 100.0);
                    best = best.min((a - b).length_squared());
                }
            }
            assert!(
                d <= best + 1e-6 && best.sqrt() - d.sqrt() < 1e-2,
                "{d} vs {best}"
            );
        }
        // Parallel and degenerate segments.
        let z = Vector::Z;
        assert!((segment_distance2(Vector::ZERO, z, Vector::X, Vector::X + z) - 1.0).abs() < 1e-6);
        assert!(
            (segment_distance2(Vector::ZERO, Vector::ZERO, Vector::X, Vector::X) - 1.0).abs()
                < 1e-6
        );
    }

    #[test]
    fn capsule_cuboid_matches_parry() {
        let mut rng = 99u64;
        let mut r = || {
            rng = rng
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((rng >> 33) as f32 / (1u64 << 31) as f32) - 0.5
        };
        let mut agree = 0;
        for _ in 0..4000 {
            let cap = SharedShape::capsule_z(0.2 * (r() + 0.5), 0.02 + 0.1 * (r() + 0.5));
            let bx = SharedShape::cuboid(
                0.05 + 0.2 * (r() + 0.5),
                0.05 + 0.2 * (r() + 0.5),
                0.05 + 0.2 * (r() + 0.5),
            );
            let pc = Pose::new(Vector::new(r(), r(), r()), Vector::new(r(), r(), r()) * 6.0);
            let pb = Pose::new(
                Vector::new(r(), r(), r()) * 0.5,
                Vector::new(r(), r(), r()) * 6.0,
            );
            let ours = hit(&pc, &cap, &pb, &bx);
            let theirs = query::intersection_test(&pc, cap.as_ref(), &pb, bx.as_ref())
                .map(|x| x.intersecting)
                .unwrap_or(true);
            if ours != theirs {
                // Only grazing contacts may differ (f32 round-off in either method).
                let d = query::distance(&pc, cap.as_ref(), &pb, bx.as_ref())
                    .map(|x| x.distance)
                    .unwrap_or(0.0);
                assert!(d.abs() < 1e-4, "disagree at distance {d}");
            } else {
                agree += 1;
            }
            // The swapped argument order goes through the same closed form.
            assert_eq!(ours, hit(&pb, &bx, &pc, &cap));
        }
        assert!(agree > 3990);
        // Segment through the box, and parallel to a face.
        let h = Vector::splat(0.1);
        assert_eq!(
            segment_box_distance2(Vector::new(-1.0, 0.0, 0.0), Vector::new(1.0, 0.0, 0.0), h),
            0.0
        );
        let d = segment_box_distance2(Vector::new(-1.0, 0.3, 0.0), Vector::new(1.0, 0.3, 0.0), h);
        assert!((d - 0.04).abs() < 1e-6);
    }
}
