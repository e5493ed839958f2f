//! The rendering stage: the configured cameras, their set-ups as episode logs record them, and
//! observations (images and the fused cloud) of any recorded frame.

use taxpose_core::{CameraConfig, Frame, Observation};

use super::Env;
use crate::camera::{default_cameras, fuse, CameraSpec, Mount};
use crate::error::{SimError, SimResult};
use crate::render::render_all;

/// The cameras called `names`, in that order, at `image_size` pixels square.
pub(super) fn select_cameras(names: &[String], image_size: u32) -> SimResult<Vec<CameraSpec>> {
    let all = default_cameras(image_size);
    let mut cameras = Vec::new();
    for name in names {
        let c = all.iter().find(|c| &c.name == name).ok_or_else(|| {
            SimError::Scene(format!(
                "unknown camera {name:?}; cameras are {:?}",
                all.iter().map(|c| c.name.as_str()).collect::<Vec<_>>()
            ))
        })?;
        cameras.push(c.clone());
    }
    Ok(cameras)
}

impl Env {
    /// Camera set-ups as recorded in episode logs.
    pub fn camera_configs(&self) -> Vec<CameraConfig> {
        self.cameras
            .iter()
            .map(|c| {
                let (mount, mount_pose) = match c.mount {
                    Mount::World(p) => ("world".to_owned(), p),
                    Mount::Hand(p) => ("panda_hand".to_owned(), p),
                };
                CameraConfig {
                    name: c.name.clone(),
                    width: c.width,
                    height: c.height,
                    intrinsics: c.intrinsics(),
                    mount,
                    mount_pose,
                }
            })
            .collect()
    }

    /// Renders the configured cameras at recorded frame `i`.
    pub fn render_frame(&self, i: usize, with_images: bool) -> SimResult<Observation> {
        let snap = self
            .snapshots
            .get(i)
            .ok_or_else(|| SimError::Episode(format!("frame {i} was not recorded")))?;
        let sim = self.sim()?;
        let images = render_all(snap, &self.cameras, &sim.labels);
        Ok(Observation {
            cloud: fuse(&images),
            images: if with_images { images } else { Vec::new() },
        })
    }

    /// The live observation: the latest frame with its rendering. Rendered once per frame:
    /// observing again before anything moved returns the same observation.
    pub fn observe(&mut self, with_images: bool) -> SimResult<(Frame, Observation)> {
        let i = self
            .frames
            .len()
            .checked_sub(1)
            .ok_or_else(|| SimError::Episode("call reset first".into()))?;
        let obs = match &self.observed {
            Some((j, obs)) if *j == i => obs,
            _ => &self.observed.insert((i, self.render_frame(i, true)?)).1,
        };
        let obs = Observation {
            cloud: obs.cloud.clone(),
            images: if with_images {
                obs.images.clone()
            } else {
                Vec::new()
            },
        };
        Ok((self.frames[i].clone(), obs))
    }
}
