//! The coloured, labelled point cloud that flows from the cameras to the network.

use nalgebra::Point3;
use serde::{Deserialize, Serialize};

use crate::error::{ensure_finite3, CoreError, Result};
use crate::se3::Pose;

/// float32 xyz, uint8 rgb and int32 segmentation labels, one row per point.
///
/// The three columns always have the same length; constructors check it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PointCloud {
    pub xyz: Vec<[f32; 3]>,
    pub rgb: Vec<[u8; 3]>,
    pub labels: Vec<i32>,
}

impl PointCloud {
    /// A cloud from its columns. Lengths must agree and coordinates must be finite.
    pub fn new(xyz: Vec<[f32; 3]>, rgb: Vec<[u8; 3]>, labels: Vec<i32>) -> Result<Self> {
        if rgb.len() != xyz.len() {
            return Err(CoreError::LengthMismatch {
                what: "rgb vs xyz",
                left: rgb.len(),
                right: xyz.len(),
            });
        }
        if labels.len() != xyz.len() {
            return Err(CoreError::LengthMismatch {
                what: "labels vs xyz",
                left: labels.len(),
                right: xyz.len(),
            });
        }
        ensure_finite3(&xyz, "point cloud xyz")?;
        Ok(Self { xyz, rgb, labels })
    }

    /// A cloud of positions only: grey, label 0.
    pub fn from_xyz(xyz: Vec<[f32; 3]>) -> Result<Self> {
        let n = xyz.len();
        Self::new(xyz, vec![[128; 3]; n], vec![0; n])
    }

    pub fn len(&self) -> usize {
        self.xyz.len()
    }

    pub fn is_empty(&self) -> bool {
        self.xyz.is_empty()
    }

    /// The points moved by a rigid transform (computed in f64, stored as f32).
    pub fn transformed(&self, pose: &Pose) -> Self {
        let xyz = self
            .xyz
            .iter()
            .map(|p| {
                let q = pose * Point3::new(p[0] as f64, p[1] as f64, p[2] as f64);
                [q.x as f32, q.y as f32, q.z as f32]
            })
            .collect();
        Self {
            xyz,
            rgb: self.rgb.clone(),
            labels: self.labels.clone(),
        }
    }

    /// The rows at `indices`, in that order. Out-of-range indices are an error.
    pub fn take(&self, indices: &[usize]) -> Result<Self> {
        if let Some(&bad) = indices.iter().find(|&&i| i >= self.len()) {
            return Err(CoreError::InvalidParameter {
                name: "indices",
                reason: format!("index {bad} out of range for {} points", self.len()),
            });
        }
        Ok(self.take_unchecked(indices))
    }

    fn take_unchecked(&self, indices: &[usize]) -> Self {
        Self {
            xyz: indices.iter().map(|&i| self.xyz[i]).collect(),
            rgb: indices.iter().map(|&i| self.rgb[i]).collect(),
            labels: indices.iter().map(|&i| self.labels[i]).collect(),
        }
    }

    /// Points whose label is in `labels`.
    pub fn select_labels(&self, labels: &[i32]) -> Self {
        self.filter(|_, l| labels.contains(&l))
    }

    /// Points whose label is not in `labels`.
    pub fn exclude_labels(&self, labels: &[i32]) -> Self {
        self.filter(|_, l| !labels.contains(&l))
    }

    /// Points inside the axis-aligned box `[min, max]` (inclusive).
    pub fn crop_box(&self, min: [f32; 3], max: [f32; 3]) -> Self {
        self.filter(|p, _| (0..3).all(|k| p[k] >= min[k] && p[k] <= max[k]))
    }

    /// Rows for which `keep(xyz, label)` holds.
    pub fn filter(&self, keep: impl Fn(&[f32; 3], i32) -> bool) -> Self {
        let idx: Vec<usize> = (0..self.len())
            .filter(|&i| keep(&self.xyz[i], self.labels[i]))
            .collect();
        self.take_unchecked(&idx)
    }

    /// All clouds stacked in order.
    pub fn concat(clouds: &[&PointCloud]) -> Self {
        let mut out = PointCloud::default();
        for c in clouds {
            out.xyz.extend_from_slice(&c.xyz);
            out.rgb.extend_from_slice(&c.rgb);
            out.labels.extend_from_slice(&c.labels);
        }
        out
    }

    /// Mean of the positions (f64), or `None` for an empty cloud.
    pub fn centroid(&self) -> Option<[f64; 3]> {
        if self.is_empty() {
            return None;
        }
        let mut s = [0.0f64; 3];
        for p in &self.xyz {
            for k in 0..3 {
                s[k] += p[k] as f64;
            }
        }
        let n = self.len() as f64;
        Some([s[0] / n, s[1] / n, s[2] / n])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Isometry3, Vector3};

    fn cloud() -> PointCloud {
        PointCloud::new(
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 2.0, 0.0],
                [0.5, 0.5, 3.0],
            ],
            vec![[255, 0, 0], [0, 255, 0], [0, 0, 255], [9, 9, 9]],
            vec![1, 2, 2, 3],
        )
        .unwrap()
    }

    #[test]
    fn constructor_checks_lengths_and_finiteness() {
        assert!(PointCloud::new(vec![[0.0; 3]], vec![], vec![0]).is_err());
        assert!(PointCloud::new(vec![[0.0; 3]], vec![[0; 3]], vec![]).is_err());
        assert!(matches!(
            PointCloud::new(vec![[f32::NAN, 0.0, 0.0]], vec![[0; 3]], vec![0]),
            Err(CoreError::NonFinite(_))
        ));
    }

    #[test]
    fn select_exclude_crop_and_take() {
        let c = cloud();
        assert_eq!(c.select_labels(&[2]).labels, vec![2, 2]);
        assert_eq!(c.exclude_labels(&[2, 3]).labels, vec![1]);
        let cropped = c.crop_box([-0.1, -0.1, -0.1], [1.0, 1.0, 1.0]);
        assert_eq!(cropped.len(), 2);
        assert_eq!(cropped.rgb[1], [0, 255, 0]);
        assert_eq!(c.take(&[3, 0]).unwrap().labels, vec![3, 1]);
        assert!(c.take(&[4]).is_err());
    }

    #[test]
    fn transform_and_concat() {
        let c = cloud();
        let t = Isometry3::new(
            Vector3::new(1.0, 2.0, 3.0),
            Vector3::z() * std::f64::consts::PI,
        );
        let moved = c.transformed(&t);
        assert!((moved.xyz[1][0] - 0.0).abs() < 1e-6);
        assert!((moved.xyz[1][1] - 2.0).abs() < 1e-6);
        assert_eq!(moved.labels, c.labels);
        let both = PointCloud::concat(&[&c, &moved]);
        assert_eq!(both.len(), 8);
        assert_eq!(both.labels[4..], c.labels[..]);
        let centroid = c.centroid().unwrap();
        assert!((centroid[2] - 0.75).abs() < 1e-12);
        assert!(PointCloud::default().centroid().is_none());
    }
}
