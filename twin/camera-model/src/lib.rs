//! Camera calibration in OpenCV's conventions: intrinsics, distortion (k1 k2 p1 p2 k3) and
//! the world-to-camera pose as `cv::projectPoints` takes it (`rvec`, `tvec`).
//!
//! World frame: x right, y up on the floor, z up. The default lab camera hangs 2.5 m above
//! the arena centre looking straight down, image x along world x and image y along -y.

pub mod marker_pattern;
pub use marker_pattern::PatternLayout;

use serde::{Deserialize, Serialize};

/// The largest image side (px).
pub const MAX_IMAGE_SIDE: u32 = 16384;

/// The longest focal length (px): a million pixels, a telephoto far beyond a lab camera.
pub const MAX_FOCAL_PX: f64 = 1e6;

/// The largest magnitude of a distortion coefficient.
pub const MAX_DISTORTION: f64 = 10.0;

/// How far the camera may be from the world origin (m).
pub const MAX_DISTANCE_M: f64 = 1000.0;

/// How far below the horizon the optical axis must point (sine of the angle, about 6 deg).
pub const MIN_DOWNWARD: f64 = 0.1;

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

/// The cameras that ship, by the name `[camera] calibration` takes.
pub const BUILT_IN_CAMERAS: [&str; 2] = ["lab", "wide-1080p"];

/// The largest camera file read (bytes): calibrations, degradation presets and tracker
/// settings are a few kB.
pub const MAX_CAMERA_FILE_BYTES: u64 = 1 << 20;

/// The text of a camera file (a calibration, a degradation preset, tracker settings),
/// refused without reading on past [`MAX_CAMERA_FILE_BYTES`] (`/dev/zero` would never end).
pub fn read_camera_file(path: &std::path::Path) -> std::io::Result<String> {
    use std::io::Read;
    let mut text = String::new();
    std::fs::File::open(path)?
        .take(MAX_CAMERA_FILE_BYTES + 1)
        .read_to_string(&mut text)?;
    if text.len() as u64 > MAX_CAMERA_FILE_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::FileTooLarge,
            "larger than 1 MB: not a camera file",
        ));
    }
    Ok(text)
}

impl CameraCalibration {
    /// The default lab camera: 640x480, 2.5 m above a 2.4 x 1.8 m arena, mild barrel distortion.
    pub fn default_lab() -> Self {
        Self::built_in("lab").expect("the lab camera ships")
    }

    /// A camera that ships with omnitwin, by name ([`BUILT_IN_CAMERAS`]): `lab` (640x480,
    /// 2.5 m above the 2.4 x 1.8 m lab arena) or `wide-1080p` (1920x1080, 2.5 m up, about
    /// 6 x 3.4 m of floor).
    pub fn built_in(name: &str) -> Option<Self> {
        let text = match name {
            "lab" => include_str!("../cameras/lab.json"),
            "wide-1080p" => include_str!("../cameras/wide-1080p.json"),
            _ => return None,
        };
        Some(Self::parse(text, &format!("<built-in {name}>")).expect("the cameras that ship are valid"))
    }

    /// Reads a calibration file.
    pub fn load(path: &std::path::Path) -> Result<Self, CalibrationError> {
        let file = path.display().to_string();
        let text = read_camera_file(path).map_err(|source| CalibrationError::Read {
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
        // Arrays of the wrong length are named before serde reports them as "trailing
        // characters" or "invalid length" without the field.
        if let Ok(serde_json::Value::Object(fields)) = serde_json::from_str::<serde_json::Value>(text) {
            for (field, want, what) in [
                ("image_size", 2, "[width, height]"),
                ("dist_coeffs", 5, "OpenCV's five coefficients [k1, k2, p1, p2, k3]"),
                ("rvec", 3, "a Rodrigues vector [x, y, z]"),
                ("tvec", 3, "a translation [x, y, z] in metres"),
            ] {
                if let Some(serde_json::Value::Array(a)) = fields.get(field)
                    && a.len() != want
                {
                    return Err(bad(
                        field,
                        format!(
                            "has {} numbers; give {what} (the rational and thin-prism models are not supported)",
                            a.len()
                        ),
                    ));
                }
            }
        }
        let c: Self = serde_json::from_str(text).map_err(|e| {
            let field = e.to_string().split('`').nth(1).unwrap_or("(file)").to_string();
            bad(&field, format!("{e}"))
        })?;
        c.validate().map_err(|(field, message)| bad(field, message))?;
        Ok(c)
    }

    /// Checks that this camera can image the floor: a plausible pinhole (positive focal
    /// lengths up to a million pixels, no skew, the principal point inside the image), a
    /// lens whose distortion keeps every pixel's ray apart from its neighbours', and a pose
    /// above the floor looking down at it. Returns the field at fault and why.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let [w, h] = self.image_size;
        if w == 0 || h == 0 || w > MAX_IMAGE_SIDE || h > MAX_IMAGE_SIDE {
            return Err((
                "image_size",
                format!("width and height must be in 1..={MAX_IMAGE_SIDE}"),
            ));
        }
        let k = &self.camera_matrix;
        let every = k
            .iter()
            .flatten()
            .chain(&self.dist_coeffs)
            .chain(&self.rvec)
            .chain(&self.tvec);
        if every.clone().any(|v| !v.is_finite()) {
            return Err(("camera_matrix", "every number must be finite".into()));
        }
        if !(k[0][0] > 0.0 && k[1][1] > 0.0) || k[2] != [0.0, 0.0, 1.0] || k[1][0] != 0.0 {
            return Err((
                "camera_matrix",
                "must be [[fx, s, cx], [0, fy, cy], [0, 0, 1]] with fx, fy > 0".into(),
            ));
        }
        if k[0][0] > MAX_FOCAL_PX || k[1][1] > MAX_FOCAL_PX {
            return Err((
                "camera_matrix",
                format!("fx and fy must be at most {MAX_FOCAL_PX:e} px"),
            ));
        }
        if k[0][1] != 0.0 {
            return Err((
                "camera_matrix",
                format!(
                    "skew {} is not 0: OpenCV's undistortPoints (the tracker) ignores skew, so it would be drawn but not tracked; calibrate with zero skew (cv::calibrateCamera's default)",
                    k[0][1]
                ),
            ));
        }
        let (cx, cy) = (k[0][2], k[1][2]);
        if !(0.0..=w as f64).contains(&cx) || !(0.0..=h as f64).contains(&cy) {
            return Err((
                "camera_matrix",
                format!("principal point ({cx}, {cy}) lies outside the {w}x{h} image"),
            ));
        }
        if let Some(d) = self.dist_coeffs.iter().find(|d| d.abs() > MAX_DISTORTION) {
            return Err((
                "dist_coeffs",
                format!(
                    "{} is beyond +-{MAX_DISTORTION}: no lens that images a floor distorts that much",
                    if d.abs() >= 1e4 {
                        format!("{d:e}")
                    } else {
                        format!("{d}")
                    }
                ),
            ));
        }
        // The radial map r -> r (1 + k1 r^2 + k2 r^4 + k3 r^6) must grow out to the image's
        // corners, or two pixels see one point and undistortion folds the image.
        let corner = [(0.0, 0.0), (w as f64, 0.0), (0.0, h as f64), (w as f64, h as f64)]
            .iter()
            .map(|&(u, v)| ((u - cx) / k[0][0]).hypot((v - cy) / k[1][1]))
            .fold(0.0, f64::max);
        let [k1, k2, _, _, k3] = self.dist_coeffs;
        let slope = |r: f64| {
            let r2 = r * r;
            1.0 + 3.0 * k1 * r2 + 5.0 * k2 * r2 * r2 + 7.0 * k3 * r2 * r2 * r2
        };
        if let Some(r) = (0..=200).map(|i| corner * i as f64 / 200.0).find(|&r| slope(r) <= 0.0) {
            return Err((
                "dist_coeffs",
                format!(
                    "the radial distortion folds back at {:.0} % of the way to the image corner: the lens would image two floor points on one pixel",
                    100.0 * r / corner.max(1e-300)
                ),
            ));
        }
        if let Some(t) = self.tvec.iter().find(|t| t.abs() > MAX_DISTANCE_M) {
            return Err((
                "tvec",
                format!("{t} m: the camera must be within {MAX_DISTANCE_M} m of the floor's origin"),
            ));
        }
        let centre = self.centre();
        if centre[2] <= 0.0 {
            return Err((
                "tvec",
                format!(
                    "puts the camera at height {:.3} m: it must hang above the floor (z > 0); world z points up",
                    centre[2]
                ),
            ));
        }
        // The optical axis in the world frame: the third row of R.
        let r = self.rotation();
        let axis_z = r[2][2];
        if axis_z >= -MIN_DOWNWARD {
            let elevation = axis_z.clamp(-1.0, 1.0).asin().to_degrees();
            return Err((
                "rvec",
                format!(
                    "points the optical axis {}: an overhead camera looks down at the floor (world z points up)",
                    if elevation >= 0.0 {
                        format!("{elevation:.1} deg above the horizon")
                    } else {
                        format!("only {:.1} deg below the horizon", -elevation)
                    }
                ),
            ));
        }
        Ok(())
    }

    /// The camera's centre in the world frame (m): `-R^T t`.
    pub fn centre(&self) -> [f64; 3] {
        let r = self.rotation();
        let t = self.tvec;
        std::array::from_fn(|j| -(r[0][j] * t[0] + r[1][j] * t[1] + r[2][j] * t[2]))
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

    fn lab_with(from: &str, to: &str) -> Result<CameraCalibration, CalibrationError> {
        let good = include_str!("../cameras/lab.json");
        assert!(good.contains(from), "{from}");
        CameraCalibration::parse(&good.replace(from, to), "cam.json")
    }

    #[test]
    fn calibrations_that_cannot_image_the_floor_are_refused() {
        for (from, to, field, why) in [
            ("-0.05, 0.01", "1e6, 0.01", "dist_coeffs", "beyond"),
            ("-0.05, 0.01", "-2.0, 0.01", "dist_coeffs", "folds back"),
            ("600.0, 0.0, 320.0", "1e300, 0.0, 320.0", "camera_matrix", "at most"),
            ("600.0, 0.0, 320.0", "600.0, 30.0, 320.0", "camera_matrix", "skew"),
            ("600.0, 0.0, 320.0", "600.0, 0.0, 9000.0", "camera_matrix", "outside"),
            ("[0.0, 0.0, 1.0]]", "[5.0, 5.0, 0.0]]", "camera_matrix", "[0, 0, 1]"),
            (
                "\"tvec\": [0.0, 0.0, 2.5]",
                "\"tvec\": [0.0, 0.0, -2.5]",
                "tvec",
                "above the floor",
            ),
            (
                "\"tvec\": [0.0, 0.0, 2.5]",
                "\"tvec\": [0.0, 0.0, 0.0]",
                "tvec",
                "above the floor",
            ),
            (
                "\"rvec\": [3.141592653589793, 0.0, 0.0]",
                "\"rvec\": [0.0, 0.0, 0.0]",
                "tvec",
                "above the floor",
            ),
            (
                "-0.05, 0.01, 0.0, 0.0, 0.0]",
                "-0.05, 0.01, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]",
                "dist_coeffs",
                "has 8 numbers",
            ),
            ("\"tvec\"", "\"skew\": 0, \"tvec\"", "skew", "unknown field"),
        ] {
            let e = lab_with(from, to).expect_err(to);
            let s = e.to_string();
            assert!(s.contains(&format!("field `{field}`")) && s.contains(why), "{to}: {s}");
        }
    }

    #[test]
    fn a_camera_looking_up_from_under_the_floor_is_refused_but_one_tilted_down_is_not() {
        // rvec 0 with the camera 2.5 m up: looking up. Move it so it is above the floor.
        let e = lab_with("\"rvec\": [3.141592653589793, 0.0, 0.0]", "\"rvec\": [0.0, 0.0, 0.0]").unwrap_err();
        assert!(e.to_string().contains("tvec"), "{e}");
        // Above the floor and looking up.
        let up = include_str!("../cameras/lab.json")
            .replace("[3.141592653589793, 0.0, 0.0]", "[0.0, 0.0, 0.0]")
            .replace("[0.0, 0.0, 2.5]", "[0.0, 0.0, -2.5]");
        let e = CameraCalibration::parse(&up, "cam.json").unwrap_err();
        assert!(
            e.to_string().contains("field `rvec`") && e.to_string().contains("looks down"),
            "{e}"
        );
        // Above the floor, looking at the horizon.
        let level = include_str!("../cameras/lab.json")
            .replace("[3.141592653589793, 0.0, 0.0]", "[1.5707963267948966, 0.0, 0.0]")
            .replace("[0.0, 0.0, 2.5]", "[0.0, 2.5, 0.0]");
        let e = CameraCalibration::parse(&level, "cam.json").unwrap_err();
        assert!(e.to_string().contains("field `rvec`"), "{e}");
        // Tilted 20 degrees off the vertical: fine.
        let c = lab_with("\"rvec\": [3.141592653589793, 0.0, 0.0]", "\"rvec\": [2.79, 0.0, 0.0]").unwrap();
        assert!(c.centre()[2] > 2.0);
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
