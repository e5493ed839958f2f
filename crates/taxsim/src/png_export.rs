//! Camera frames as PNG files: RGB as is, depth as 16-bit millimetres, labels as a colour map.

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use taxpose_core::CameraImage;

use crate::error::{SimError, SimResult};

fn write_png(
    path: &Path,
    w: u32,
    h: u32,
    color: png::ColorType,
    depth: png::BitDepth,
    data: &[u8],
) -> SimResult<()> {
    let file = BufWriter::new(File::create(path)?);
    let mut enc = png::Encoder::new(file, w, h);
    enc.set_color(color);
    enc.set_depth(depth);
    let mut writer = enc
        .write_header()
        .map_err(|e| SimError::Episode(format!("png: {e}")))?;
    writer
        .write_image_data(data)
        .map_err(|e| SimError::Episode(format!("png: {e}")))?;
    Ok(())
}

/// A stable, distinct colour per label (golden-ratio hue steps); black for "nothing".
fn label_color(label: i32) -> [u8; 3] {
    if label < 0 {
        return [0, 0, 0];
    }
    let h = (label as f64 * 0.618_033_988_75).fract() * 6.0;
    let x = (1.0 - (h % 2.0 - 1.0).abs()) * 255.0;
    let (r, g, b) = match h as u32 {
        0 => (255.0, x, 0.0),
        1 => (x, 255.0, 0.0),
        2 => (0.0, 255.0, x),
        3 => (0.0, x, 255.0),
        4 => (x, 0.0, 255.0),
        _ => (255.0, 0.0, x),
    };
    [r as u8, g as u8, b as u8]
}

/// Writes `<prefix>_rgb.png`, `<prefix>_depth.png` and `<prefix>_labels.png`.
pub fn export_image(img: &CameraImage, dir: &Path, prefix: &str) -> SimResult<()> {
    std::fs::create_dir_all(dir)?;
    let (w, h) = (img.width, img.height);
    write_png(
        &dir.join(format!("{prefix}_rgb.png")),
        w,
        h,
        png::ColorType::Rgb,
        png::BitDepth::Eight,
        &img.rgb,
    )?;
    let depth: Vec<u8> = img
        .depth
        .iter()
        .flat_map(|d| ((d * 1000.0).round().clamp(0.0, 65535.0) as u16).to_be_bytes())
        .collect();
    write_png(
        &dir.join(format!("{prefix}_depth.png")),
        w,
        h,
        png::ColorType::Grayscale,
        png::BitDepth::Sixteen,
        &depth,
    )?;
    let labels: Vec<u8> = img.labels.iter().flat_map(|&l| label_color(l)).collect();
    write_png(
        &dir.join(format!("{prefix}_labels.png")),
        w,
        h,
        png::ColorType::Rgb,
        png::BitDepth::Eight,
        &labels,
    )
}
