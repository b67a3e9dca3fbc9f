//! Camera calibration in OpenCV's conventions: intrinsics, distortion (k1 k2 p1 p2 k3) and
//! the world-to-camera pose as `cv::projectPoints` takes it (`rvec`, `tvec`).
//!
//! World frame: x right, y up on the floor, z up. The default lab camera hangs 2.5 m above
//! the arena centre looking straight down, image x along world x and image y along -y.

use serde::{Deserialize, Serialize};

/// Why a calibration file was refused.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    /// Not readable.
    #[error("{file}: cannot read the calibration: {source}")]
    Read {
        /// The file.
        file: String,
        /// Why.
        source: std::io::Error,
    },
    /// Not valid JSON for a calibration, or a value out of range.
    #[error("{file}: field `{field}`: {message}")]
    Invalid {
        /// The file.
        file: String,
        /// The field.
        field: String,
        /// What is wrong.
        message: String,
    },
}

/// A pinhole camera with lens distortion, OpenCV style.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraCalibration {
    /// `[width, height]` (px).
    pub image_size: [u32; 2],
    /// `[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]` (px).
    pub camera_matrix: [[f64; 3]; 3],
    /// `[k1, k2, p1, p2, k3]`.
    pub dist_coeffs: [f64; 5],
    /// World-to-camera rotation as a Rodrigues vector (rad).
    pub rvec: [f64; 3],
    /// World-to-camera translation (m).
    pub tvec: [f64; 3],
}

impl CameraCalibration {
    /// The default lab camera: 640x480, 2.5 m above a 2.4 x 1.8 m arena, mild barrel distortion.
    pub fn default_lab() -> Self {
        Self::parse(include_str!("../cameras/lab.json"), "<built-in lab.json>").expect("valid built-in calibration")
    }

    /// Reads a calibration file.
    pub fn load(path: &std::path::Path) -> Result<Self, CalibrationError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| CalibrationError::Read {
            file: file.clone(),
            source,
        })?;
        Self::parse(&text, &file)
    }

    /// Parses and checks calibration JSON; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Self, CalibrationError> {
        let bad = |field: &str, message: String| CalibrationError::Invalid {
            file: file.into(),
            field: field.into(),
            message,
        };
        let c: Self = serde_json::from_str(text).map_err(|e| {
            let field = e.to_string().split('`').nth(1).unwrap_or("(file)").to_string();
            bad(&field, format!("{e}"))
        })?;
        if c.image_size[0] == 0 || c.image_size[1] == 0 || c.image_size[0] > 16384 || c.image_size[1] > 16384 {
            return Err(bad("image_size", "width and height must be in 1..=16384".into()));
        }
        let k = &c.camera_matrix;
        if !(k[0][0] > 0.0 && k[1][1] > 0.0) || k[2] != [0.0, 0.0, 1.0] || k[1][0] != 0.0 {
            return Err(bad(
                "camera_matrix",
                "must be [[fx, s, cx], [0, fy, cy], [0, 0, 1]] with fx, fy > 0".into(),
            ));
        }
        let all = k.iter().flatten().chain(&c.dist_coeffs).chain(&c.rvec).chain(&c.tvec);
        if all.clone().any(|v| !v.is_finite()) {
            return Err(bad("camera_matrix", "every number must be finite".into()));
        }
        Ok(c)
    }

    /// The world-to-camera rotation matrix (Rodrigues).
    pub fn rotation(&self) -> [[f64; 3]; 3] {
        let [x, y, z] = self.rvec;
        let theta = (x * x + y * y + z * z).sqrt();
        if theta < 1e-12 {
            return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        }
        let (kx, ky, kz) = (x / theta, y / theta, z / theta);
        let (s, c) = theta.sin_cos();
        let v = 1.0 - c;
        [
            [c + kx * kx * v, kx * ky * v - kz * s, kx * kz * v + ky * s],
            [ky * kx * v + kz * s, c + ky * ky * v, ky * kz * v - kx * s],
            [kz * kx * v - ky * s, kz * ky * v + kx * s, c + kz * kz * v],
        ]
    }

    /// Projects a world point (m) to pixel coordinates, lens distortion included; `None`
    /// when the point is behind the camera.
    pub fn project(&self, p: [f64; 3]) -> Option<[f64; 2]> {
        let r = self.rotation();
        self.project_with(&r, p)
    }

    /// [`Self::project`] with a precomputed rotation.
    pub fn project_with(&self, r: &[[f64; 3]; 3], p: [f64; 3]) -> Option<[f64; 2]> {
        let t = self.tvec;
        let xc = r[0][0] * p[0] + r[0][1] * p[1] + r[0][2] * p[2] + t[0];
        let yc = r[1][0] * p[0] + r[1][1] * p[1] + r[1][2] * p[2] + t[1];
        let zc = r[2][0] * p[0] + r[2][1] * p[1] + r[2][2] * p[2] + t[2];
        if zc <= 1e-9 {
            return None;
        }
        let (x, y) = (xc / zc, yc / zc);
        let [k1, k2, p1, p2, k3] = self.dist_coeffs;
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        let xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
        let yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
        let k = &self.camera_matrix;
        Some([k[0][0] * xd + k[0][1] * yd + k[0][2], k[1][1] * yd + k[1][2]])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_camera_sees_the_arena_centre_at_the_principal_point() {
        let c = CameraCalibration::default_lab();
        let p = c.project([0.0, 0.0, 0.0]).unwrap();
        assert!((p[0] - 320.0).abs() < 1e-9 && (p[1] - 240.0).abs() < 1e-9, "{p:?}");
        // World +x is image right, world +y is image up.
        let right = c.project([0.5, 0.0, 0.0]).unwrap();
        let up = c.project([0.0, 0.5, 0.0]).unwrap();
        assert!(right[0] > 320.0 && (right[1] - 240.0).abs() < 1e-9);
        assert!(up[1] < 240.0 && (up[0] - 320.0).abs() < 1e-9);
    }

    #[test]
    fn the_whole_arena_is_in_view() {
        let c = CameraCalibration::default_lab();
        for corner in [[-1.2, -0.9], [1.2, -0.9], [1.2, 0.9], [-1.2, 0.9]] {
            let p = c.project([corner[0], corner[1], 0.0]).unwrap();
            assert!(
                p[0] > 0.0 && p[0] < 640.0 && p[1] > 0.0 && p[1] < 480.0,
                "{corner:?} -> {p:?}"
            );
        }
    }

    #[test]
    fn tall_markers_appear_farther_from_the_centre() {
        let c = CameraCalibration::default_lab();
        let floor = c.project([1.0, 0.7, 0.0]).unwrap();
        let top = c.project([1.0, 0.7, 0.12]).unwrap();
        assert!(
            top[0] > floor[0] && top[1] < floor[1],
            "perspective pushes tall points outwards"
        );
    }

    #[test]
    fn bad_calibrations_name_the_field() {
        let e = CameraCalibration::parse(r#"{"image_size": [0, 480]}"#, "x.json").unwrap_err();
        assert!(e.to_string().contains("x.json"), "{e}");
        let good = include_str!("../cameras/lab.json");
        let e =
            CameraCalibration::parse(&good.replace("600.0, 0.0, 320.0", "-600.0, 0.0, 320.0"), "x.json").unwrap_err();
        assert!(e.to_string().contains("camera_matrix"), "{e}");
    }
}
