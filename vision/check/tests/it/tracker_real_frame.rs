//! A frame not made by our renderer: drawn with OpenCV's own calls (`projectPoints`,
//! `fillPoly`, `circle`) in BGR, with Gaussian sensor noise (`randn`), then tracked.

use omni_vision::{Calibration, FastTracker, PixelFormat, TrackerConfig};
use omni_vision_check::difference;
use opencv::core::{self, Mat, Point, Point2d, Point3d, Scalar, Vector};
use opencv::prelude::*;
use opencv::{calib3d, imgproc};

fn project(cal: &Calibration, pts: &[[f64; 3]]) -> Vec<Point> {
    let obj: Vector<Point3d> = pts.iter().map(|p| Point3d::new(p[0], p[1], p[2])).collect();
    let (rvec, tvec) = (Mat::from_slice(&cal.rvec).unwrap(), Mat::from_slice(&cal.tvec).unwrap());
    let k = Mat::from_slice_2d(&cal.camera_matrix).unwrap();
    let d = Mat::from_slice(&cal.dist_coeffs).unwrap();
    let mut img: Vector<Point2d> = Vector::new();
    calib3d::project_points_def(&obj, &rvec, &tvec, &k, &d, &mut img).unwrap();
    img.iter()
        .map(|p| Point::new(p.x.round() as i32, p.y.round() as i32))
        .collect()
}

#[test]
fn markers_drawn_by_opencv_with_noise_are_found_where_drawn() {
    let cal: Calibration = Calibration::default_lab();
    let mut frame =
        Mat::new_rows_cols_with_default(480, 640, core::CV_8UC3, Scalar::new(95.0, 100.0, 104.0, 0.0)).unwrap();
    let (x, y, psi, h) = (0.45, -0.3, 2.2f64, 0.12);
    let (s, c) = psi.sin_cos();
    let corners: Vec<[f64; 3]> = [[-0.03, -0.03], [0.03, -0.03], [0.03, 0.03], [-0.03, 0.03]]
        .iter()
        .map(|p| [x + c * p[0] - s * p[1], y + s * p[0] + c * p[1], h])
        .collect();
    let square: Vector<Vector<Point>> = Vector::from_iter([Vector::from_iter(project(&cal, &corners))]);
    // BGR: green paper and a yellow disc.
    imgproc::fill_poly_def(&mut frame, &square, Scalar::new(20.0, 200.0, 30.0, 0.0)).unwrap();
    let head = project(&cal, &[[x + 0.08 * c, y + 0.08 * s, h]])[0];
    imgproc::circle(
        &mut frame,
        head,
        5,
        Scalar::new(10.0, 225.0, 230.0, 0.0),
        -1,
        imgproc::LINE_AA,
        0,
    )
    .unwrap();
    // Sensor noise, sigma 6 grey levels, saturating back to 8 bits.
    let mut wide = Mat::default();
    frame.convert_to(&mut wide, core::CV_16SC3, 1.0, 0.0).unwrap();
    let mut noise = Mat::new_rows_cols_with_default(480, 640, core::CV_16SC3, Scalar::all(0.0)).unwrap();
    core::set_rng_seed(7).unwrap();
    core::randn(&mut noise, &Scalar::all(0.0), &Scalar::all(6.0)).unwrap();
    let mut noisy = Mat::default();
    core::add_def(&wide, &noise, &mut noisy).unwrap();
    let mut bgr = Mat::default();
    noisy.convert_to(&mut bgr, core::CV_8UC3, 1.0, 0.0).unwrap();

    let mut fast = FastTracker::new(cal, TrackerConfig::default()).unwrap();
    let bytes = bgr.data_bytes().unwrap();
    let d = fast.reference().track(bytes, 640, 480, PixelFormat::Bgr8).unwrap();
    let quick = fast.track(bytes, 640, 480, PixelFormat::Bgr8).unwrap();
    assert!(difference(&d, &quick) <= 0.1, "fast {quick:?} vs reference {d:?}");
    assert_eq!(d.robots.len(), 1, "{d:?}");
    let r = &d.robots[0];
    let err = (r.x - x).hypot(r.y - y);
    let heading = ((r.psi - psi + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI).abs();
    eprintln!(
        "OpenCV-drawn noisy frame: position {:.2} mm off, heading {:.2} deg off",
        err * 1e3,
        heading.to_degrees()
    );
    assert_eq!(r.colour, "green");
    assert!(err < 3e-3, "{err}");
    assert!(heading.to_degrees() < 3.0, "{}", heading.to_degrees());
}
