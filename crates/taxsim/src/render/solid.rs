//! The scene's shapes as analytic solids for the renderer: exact ray tests for the four
//! primitives the simulator builds (cuboid, ball, cylinder, capsule), each in its own frame,
//! with parry's generic ray cast kept for any other shape.
//!
//! Rays are `o + t d` with `d` not normalized: a pixel's direction has unit forward component in
//! the camera frame, so `t` is the planar depth. Rotations keep `t`, so each test runs in the
//! solid's frame. An origin inside a solid hits at `t = 0` (parry's `solid = true`).

use nalgebra::{Isometry3, Point3, Vector3};
use rapier3d::parry::query::Ray;
use rapier3d::prelude::{Pose, SharedShape};

pub(crate) type V3 = Vector3<f32>;

/// A solid in its own frame.
pub(crate) enum Solid {
    /// Half extents.
    Cuboid(V3),
    Ball(f32),
    /// Along y, as parry's cylinder.
    Cylinder {
        half_height: f32,
        radius: f32,
    },
    /// Segment from `a` along the unit `axis` for `length`.
    Capsule {
        a: V3,
        axis: V3,
        length: f32,
        radius: f32,
    },
    /// Any other shape, cast by parry in the world frame.
    Other(SharedShape, Pose),
}

impl Solid {
    pub(crate) fn new(shape: &SharedShape, pose: &Pose) -> Self {
        if let Some(c) = shape.as_cuboid() {
            let h = c.half_extents;
            Solid::Cuboid(V3::new(h.x, h.y, h.z))
        } else if let Some(b) = shape.as_ball() {
            Solid::Ball(b.radius)
        } else if let Some(c) = shape.as_cylinder() {
            Solid::Cylinder {
                half_height: c.half_height,
                radius: c.radius,
            }
        } else if let Some(c) = shape.as_capsule() {
            let a = V3::new(c.segment.a.x, c.segment.a.y, c.segment.a.z);
            let b = V3::new(c.segment.b.x, c.segment.b.y, c.segment.b.z);
            let length = (b - a).norm();
            let axis = if length > 0.0 {
                (b - a) / length
            } else {
                V3::z()
            };
            Solid::Capsule {
                a,
                axis,
                length,
                radius: c.radius,
            }
        } else {
            Solid::Other(shape.clone(), *pose)
        }
    }

    /// World-frame corners of a box around the solid, which sits at `world`.
    pub(crate) fn world_corners(&self, world: &Isometry3<f64>) -> [Point3<f64>; 8] {
        let (lo, hi) = match *self {
            Solid::Cuboid(h) => (-h, h),
            Solid::Ball(r) => (V3::repeat(-r), V3::repeat(r)),
            Solid::Cylinder {
                half_height,
                radius,
            } => {
                let h = V3::new(radius, half_height, radius);
                (-h, h)
            }
            Solid::Capsule {
                a,
                axis,
                length,
                radius,
            } => {
                let b = a + axis * length;
                (
                    a.inf(&b) - V3::repeat(radius),
                    a.sup(&b) + V3::repeat(radius),
                )
            }
            Solid::Other(ref shape, ref pose) => {
                // Parry's world-frame box: the corners need no transform.
                let b = shape.compute_aabb(pose);
                let v = |p: rapier3d::math::Vector| Point3::new(p.x as f64, p.y as f64, p.z as f64);
                return box_corners(v(b.mins), v(b.maxs));
            }
        };
        box_corners(Point3::from(lo.cast()), Point3::from(hi.cast())).map(|p| world * p)
    }

    /// The first hit of `o + t d` at `t < best`, in the solid's frame: its time and the
    /// outward normal there (zero for an origin inside, as parry reports it). For
    /// [`Solid::Other`], `o` and `d` are the world ray and the normal is in the world frame.
    #[inline]
    pub(crate) fn hit(&self, o: &V3, d: &V3, best: f32) -> Option<(f32, V3)> {
        let (t, n) = match *self {
            Solid::Cuboid(h) => cuboid(o, d, &h),
            Solid::Ball(r) => sphere(o, d, r * r).map(|t| (t, (o + d * t) / r)),
            Solid::Cylinder {
                half_height,
                radius,
            } => cylinder(o, d, half_height, radius),
            Solid::Capsule {
                a,
                axis,
                length,
                radius,
            } => capsule(&(o - a), d, &axis, length, radius),
            Solid::Other(ref shape, ref pose) => shape
                .cast_ray_and_get_normal(pose, &world_ray(o, d), best, true)
                .map(|i| {
                    let n = i.normal;
                    (i.time_of_impact, V3::new(n.x, n.y, n.z))
                }),
        }?;
        (t < best).then_some((t, if t > 0.0 { n } else { V3::zeros() }))
    }
}

fn box_corners(lo: Point3<f64>, hi: Point3<f64>) -> [Point3<f64>; 8] {
    std::array::from_fn(|i| {
        Point3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    })
}

fn world_ray(o: &V3, d: &V3) -> Ray {
    Ray::new(
        rapier3d::math::Vector::new(o.x, o.y, o.z),
        rapier3d::math::Vector::new(d.x, d.y, d.z),
    )
}

/// Slab test against the box `[-h, h]`; the normal is the entered face's.
#[inline]
fn cuboid(o: &V3, d: &V3, h: &V3) -> Option<(f32, V3)> {
    let mut near = f32::NEG_INFINITY;
    let mut far = f32::INFINITY;
    let mut face = 0;
    for i in 0..3 {
        if d[i] == 0.0 {
            if o[i].abs() > h[i] {
                return None;
            }
            continue;
        }
        let inv = 1.0 / d[i];
        let t1 = (-h[i] - o[i]) * inv;
        let t2 = (h[i] - o[i]) * inv;
        let enter = t1.min(t2);
        if enter > near {
            near = enter;
            face = i;
        }
        far = far.min(t1.max(t2));
    }
    if near > far || far < 0.0 {
        return None;
    }
    // Built from selects: writing `n[face]` through memory and reading `n` back stalls store
    // forwarding, which cost a fifth of the renderer's time.
    let s = -d[face].signum();
    let n = V3::new(
        if face == 0 { s } else { 0.0 },
        if face == 1 { s } else { 0.0 },
        if face == 2 { s } else { 0.0 },
    );
    Some((near.max(0.0), n))
}

/// The sphere of squared radius `r2` about the origin.
#[inline]
fn sphere(o: &V3, d: &V3, r2: f32) -> Option<f32> {
    let c = o.norm_squared() - r2;
    if c <= 0.0 {
        return Some(0.0);
    }
    let b = o.dot(d);
    if b >= 0.0 {
        return None;
    }
    let a = d.norm_squared();
    let disc = b * b - a * c;
    (disc >= 0.0).then(|| (-b - disc.sqrt()) / a)
}

/// The cylinder of radius `r` about the y axis between `y = -hh` and `y = hh`.
#[inline]
fn cylinder(o: &V3, d: &V3, hh: f32, r: f32) -> Option<(f32, V3)> {
    let c = o.x * o.x + o.z * o.z - r * r;
    if c <= 0.0 && o.y.abs() <= hh {
        return Some((0.0, V3::zeros()));
    }
    let mut best: Option<(f32, V3)> = None;
    let a = d.x * d.x + d.z * d.z;
    if a > 0.0 && c > 0.0 {
        let b = o.x * d.x + o.z * d.z;
        let disc = b * b - a * c;
        if b < 0.0 && disc >= 0.0 {
            let t = (-b - disc.sqrt()) / a;
            if (o.y + t * d.y).abs() <= hh {
                best = Some((t, V3::new(o.x + t * d.x, 0.0, o.z + t * d.z) / r));
            }
        }
    }
    if o.y.abs() > hh && d.y != 0.0 {
        let t = (hh.copysign(o.y) - o.y) / d.y;
        let (x, z) = (o.x + t * d.x, o.z + t * d.z);
        if t >= 0.0 && x * x + z * z <= r * r && best.is_none_or(|(b, _)| t < b) {
            best = Some((t, V3::new(0.0, o.y.signum(), 0.0)));
        }
    }
    best
}

/// The capsule of radius `r` about the segment from the origin along `axis` for `len`.
#[inline]
fn capsule(o: &V3, d: &V3, axis: &V3, len: f32, r: f32) -> Option<(f32, V3)> {
    let r2 = r * r;
    let s0 = o.dot(axis).clamp(0.0, len);
    if (o - axis * s0).norm_squared() <= r2 {
        return Some((0.0, V3::zeros()));
    }
    let (os, ds) = (o.dot(axis), d.dot(axis));
    let (op, dp) = (o - axis * os, d - axis * ds);
    let a = dp.norm_squared();
    // The side first: a hit there is the capsule's first; otherwise the nearer end cap.
    if a > 0.0 {
        let b = op.dot(&dp);
        let c = op.norm_squared() - r2;
        let disc = b * b - a * c;
        if b < 0.0 && disc >= 0.0 {
            let t = (-b - disc.sqrt()) / a;
            if (0.0..=len).contains(&(os + t * ds)) {
                return Some((t, (op + dp * t) / r));
            }
        }
    }
    let mut best: Option<(f32, V3)> = None;
    for end in [0.0, len] {
        let oc = o - axis * end;
        if let Some(t) = sphere(&oc, d, r2) {
            if best.is_none_or(|(b, _)| t < b) {
                best = Some((t, (oc + d * t) / r));
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    impl Solid {
        /// Signed distance of `p` from the surface (negative inside), in the solid's frame.
        fn surface_distance(&self, p: &V3) -> f32 {
            match *self {
                Solid::Cuboid(h) => (p.abs() - h).max(),
                Solid::Ball(r) => p.norm() - r,
                Solid::Cylinder {
                    half_height,
                    radius,
                } => ((p.x * p.x + p.z * p.z).sqrt() - radius).max(p.y.abs() - half_height),
                Solid::Capsule {
                    a,
                    axis,
                    length,
                    radius,
                } => {
                    let s = (p - a).dot(&axis).clamp(0.0, length);
                    (p - a - axis * s).norm() - radius
                }
                Solid::Other(..) => unreachable!("the four primitives only"),
            }
        }
    }

    /// The first hit of `o + t d` by sphere tracing on [`Solid::surface_distance`] (a lower
    /// bound on the distance to each solid), with the ray's closest approach for misses.
    fn march(solid: &Solid, o: &V3, d: &V3) -> (Option<f32>, f32) {
        let (mut t, mut closest) = (0f32, f32::MAX);
        for _ in 0..20_000 {
            let sd = solid.surface_distance(&(o + d * t));
            if sd < 1e-6 {
                return (Some(t), 0.0);
            }
            closest = closest.min(sd);
            t += sd / d.norm();
            if t > 10.0 {
                break;
            }
        }
        (None, closest)
    }

    #[test]
    fn each_primitive_hits_where_marching_finds_it() {
        // Rays from a ring of origins through a grid of targets around each primitive. Every hit
        // is on the surface with sphere tracing finding nothing before it; rays on which the two
        // disagree pass within 0.1 mm of the surface. Parry's analytic casts (cuboid, ball) give the same times; its cylinders and
        // capsules are cast by GJK, millimetres off at rims.
        let shapes = [
            SharedShape::cuboid(0.1, 0.2, 0.05),
            SharedShape::ball(0.07),
            SharedShape::cylinder(0.12, 0.04),
            SharedShape::capsule_z(0.08, 0.03),
        ];
        for shape in &shapes {
            let kind = shape.shape_type();
            let solid = Solid::new(shape, &Pose::IDENTITY);
            let analytic = shape.as_cuboid().is_some() || shape.as_ball().is_some();
            let (mut hits, mut normals_off) = (0, 0);
            for k in 0..24 {
                let phi = k as f32 * 0.37;
                let o = V3::new(
                    0.6 * phi.cos(),
                    0.6 * phi.sin(),
                    0.3 * (k as f32 * 0.9).sin(),
                );
                for i in 0..15 {
                    for j in 0..15 {
                        let target = V3::new(
                            (i as f32 - 7.0) * 0.02,
                            (j as f32 - 7.0) * 0.02,
                            0.01 * j as f32 - 0.05,
                        );
                        let d = (target - o) * 1.7;
                        let ours = solid.hit(&o, &d, 10.0);
                        match (ours, march(&solid, &o, &d)) {
                            (Some((t, n)), (Some(tm), _)) => {
                                // On the surface, where marching stops (short of it at
                                // shallow angles), and not inside anywhere before it.
                                let off = solid.surface_distance(&(o + d * t));
                                assert!(off.abs() < 2e-6, "{kind:?}: {off} off the surface");
                                assert!((t - tm).abs() < 1e-3, "{kind:?}: {t}, marching {tm}");
                                for k in 0..256 {
                                    let before = o + d * (t * k as f32 / 256.0);
                                    assert!(solid.surface_distance(&before) > -1e-6);
                                }
                                let parry = shape
                                    .cast_ray_and_get_normal(
                                        &Pose::IDENTITY,
                                        &world_ray(&o, &d),
                                        10.0,
                                        true,
                                    )
                                    .expect("parry hits what marching hits");
                                if analytic {
                                    let tp = parry.time_of_impact;
                                    assert!((t - tp).abs() < 1e-5, "{kind:?}: {t} against {tp}");
                                }
                                // The distance's gradient is the face normal away from edges.
                                let p = o + d * t;
                                let grad = V3::from_fn(|i, _| {
                                    let e = V3::ith(i, 1e-4);
                                    solid.surface_distance(&(p + e))
                                        - solid.surface_distance(&(p - e))
                                });
                                if (n - grad.normalize()).norm() > 1e-2 {
                                    normals_off += 1;
                                }
                                hits += 1;
                            }
                            (None, (None, _)) => {}
                            (_, (_, closest)) => {
                                assert!(closest < 1e-4, "{kind:?}: {ours:?}, closest {closest}")
                            }
                        }
                    }
                }
            }
            assert!(hits > 300, "{kind:?}: {hits} hits");
            // Rays that land on an edge may disagree on which face they hit.
            assert!(
                normals_off * 50 <= hits,
                "{kind:?}: {normals_off} of {hits} normals differ"
            );
        }
    }

    #[test]
    fn an_origin_inside_hits_at_zero_and_far_hits_are_cut() {
        let ball = Solid::Ball(0.1);
        assert_eq!(
            ball.hit(&V3::zeros(), &V3::z(), 5.0),
            Some((0.0, V3::zeros()))
        );
        let o = V3::new(0.0, 0.0, -1.0);
        let (t, n) = ball.hit(&o, &V3::z(), 5.0).unwrap();
        assert!(
            (t - 0.9).abs() < 1e-6 && (n + V3::z()).norm() < 1e-6,
            "{t} {n}"
        );
        assert_eq!(ball.hit(&o, &V3::z(), 0.5), None);
        assert_eq!(ball.hit(&o, &-V3::z(), 5.0), None);
    }
}
