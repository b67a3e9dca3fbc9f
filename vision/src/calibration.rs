//! The camera calibration as the tracker reads it (the JSON the twin's renderer uses, in
//! OpenCV conventions), and pixel-to-world on a horizontal plane.

use opencv::core::{Mat, Point2f, Vector};
use opencv::prelude::*;

/// The tracker's calibration is the camera model the renderer uses (`omni-camera`): one
/// type, one validation, so a file the tracker takes is one the twin can draw.
pub use omni_camera::{CalibrationError, CameraCalibration as Calibration};

/// Pixel to floor for the tracker, through OpenCV's undistortion.
pub trait PlaneMapping {
    /// Maps pixels to the world plane `z = height` (m): undistort (OpenCV), then intersect
    /// the viewing ray with the plane. Robots are tall: their markers must be mapped on the
    /// marker's plane, not the floor.
    fn pixels_to_plane(&self, pixels: &[[f64; 2]], height: f64) -> opencv::Result<Vec<Option<[f64; 2]>>>;
}

/// The world-to-camera rotation, from `rvec` by OpenCV's Rodrigues.
fn rotation(c: &Calibration) -> opencv::Result<[[f64; 3]; 3]> {
    let rvec = Mat::from_slice(&c.rvec)?;
    let mut r = Mat::default();
    opencv::calib3d::rodrigues(&rvec, &mut r, &mut opencv::core::no_array())?;
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = *r.at_2d::<f64>(i as i32, j as i32)?;
        }
    }
    Ok(out)
}

impl PlaneMapping for Calibration {
    fn pixels_to_plane(&self, pixels: &[[f64; 2]], height: f64) -> opencv::Result<Vec<Option<[f64; 2]>>> {
        if pixels.is_empty() {
            return Ok(Vec::new());
        }
        let src: Vector<Point2f> = pixels.iter().map(|p| Point2f::new(p[0] as f32, p[1] as f32)).collect();
        let k = Mat::from_slice_2d(&self.camera_matrix)?;
        let d = Mat::from_slice(&self.dist_coeffs)?;
        let mut normalised: Vector<Point2f> = Vector::new();
        opencv::calib3d::undistort_points(
            &src,
            &mut normalised,
            &k,
            &d,
            &opencv::core::no_array(),
            &opencv::core::no_array(),
        )?;
        let r = rotation(self)?;
        let t = self.tvec;
        // Camera centre in the world: C = -R^T t.
        let c = [
            -(r[0][0] * t[0] + r[1][0] * t[1] + r[2][0] * t[2]),
            -(r[0][1] * t[0] + r[1][1] * t[1] + r[2][1] * t[2]),
            -(r[0][2] * t[0] + r[1][2] * t[1] + r[2][2] * t[2]),
        ];
        Ok(normalised
            .iter()
            .map(|n| {
                let dc = [n.x as f64, n.y as f64, 1.0];
                let dw = [
                    r[0][0] * dc[0] + r[1][0] * dc[1] + r[2][0] * dc[2],
                    r[0][1] * dc[0] + r[1][1] * dc[1] + r[2][1] * dc[2],
                    r[0][2] * dc[0] + r[1][2] * dc[1] + r[2][2] * dc[2],
                ];
                if dw[2].abs() < 1e-12 {
                    return None;
                }
                let s = (height - c[2]) / dw[2];
                (s > 0.0).then(|| [c[0] + s * dw[0], c[1] + s * dw[1]])
            })
            .collect())
    }
}
