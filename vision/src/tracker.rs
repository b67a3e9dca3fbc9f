//! The reference tracker: the thesis' steps in order (2.3.1): BGR/RGB -> HSV, `inRange`
//! per colour, erosion, Canny, `findContours`, moments; then area filters, association of
//! heading markers to centre markers, pixel -> world on the marker's plane, heading by atan2.

use crate::calibration::{Calibration, PlaneMapping};
use crate::colour_range::ColourRange;
use crate::detections::{Detections, ObjectDetection, RobotDetection, object_kind};
use crate::tracker_config::TrackerConfig;
use opencv::core::{self, Mat, MatTraitConst, Point, Scalar, Vec3b, Vector};
use opencv::imgproc;

/// Channel order of the frame buffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PixelFormat {
    /// Red, green, blue (our renderer).
    Rgb8,
    /// Blue, green, red (OpenCV's and most cameras' order).
    Bgr8,
}

/// A frame the tracker cannot use; nothing else is ever an error.
#[derive(Debug, thiserror::Error)]
pub enum TrackError {
    /// No pixels.
    #[error("the frame is empty")]
    Empty,
    /// The buffer does not hold `width x height x 3` bytes.
    #[error("the frame buffer has {got} bytes, {width}x{height} RGB needs {need}: wrong size or channel count")]
    BufferSize {
        /// Bytes given.
        got: usize,
        /// Width (px).
        width: u32,
        /// Height (px).
        height: u32,
        /// Bytes needed.
        need: usize,
    },
    /// The frame is not the calibrated size.
    #[error("the frame is {width}x{height} but the calibration is for {cal_width}x{cal_height}")]
    WrongSize {
        /// Frame width.
        width: u32,
        /// Frame height.
        height: u32,
        /// Calibrated width.
        cal_width: u32,
        /// Calibrated height.
        cal_height: u32,
    },
    /// The fast tracker's colour table holds at most 7 colours.
    #[error(
        "the fast tracker takes at most 7 colours, the settings have {0}: use the reference tracker or fewer colours"
    )]
    TooManyColours(usize),
    /// OpenCV failed.
    #[error("OpenCV: {0}")]
    OpenCv(#[from] opencv::Error),
}

/// Caps the threads OpenCV's own loops may use (`cv::setNumThreads`); 1 measures one core.
pub fn set_opencv_threads(n: i32) -> Result<(), TrackError> {
    core::set_num_threads(n)?;
    Ok(())
}

/// One colour blob: centroid (px) and area (px).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Blob {
    pub(crate) u: f64,
    pub(crate) v: f64,
    pub(crate) area: f64,
}

/// Whether two boxes overlap or come within `gap` pixels of each other.
pub(crate) fn near(a: &core::Rect, b: &core::Rect, gap: i32) -> bool {
    a.x <= b.x + b.width + gap
        && b.x <= a.x + a.width + gap
        && a.y <= b.y + b.height + gap
        && b.y <= a.y + a.height + gap
}

/// `r` grown by `before` pixels left and up and `after` pixels right and down, clipped to
/// a `w x h` image.
pub(crate) fn grow(r: core::Rect, before: i32, after: i32, w: i32, h: i32) -> core::Rect {
    let (x0, y0) = ((r.x - before).max(0), (r.y - before).max(0));
    let (x1, y1) = ((r.x + r.width + after).min(w), (r.y + r.height + after).min(h));
    core::Rect::new(x0, y0, x1 - x0, y1 - y0)
}

/// The `inRange` mask of one colour in an HSV image, both halves of a wrapping hue OR-ed.
pub(crate) fn colour_mask(hsv: &impl core::ToInputArray, range: &ColourRange, mask: &mut Mat) -> opencv::Result<()> {
    let mut part = Mat::default();
    for (i, (lo, hi)) in range.bounds().into_iter().enumerate() {
        let (lo, hi) = (
            Scalar::new(lo[0], lo[1], lo[2], 0.0),
            Scalar::new(hi[0], hi[1], hi[2], 0.0),
        );
        if i == 0 {
            core::in_range(hsv, &lo, &hi, mask)?;
        } else {
            core::in_range(hsv, &lo, &hi, &mut part)?;
            let m = mask.clone();
            core::bitwise_or(&m, &part, mask, &core::no_array())?;
        }
    }
    Ok(())
}

/// The tracker with its calibration and settings.
#[derive(Debug, Clone)]
pub struct Tracker {
    calib: Calibration,
    config: TrackerConfig,
}

impl Tracker {
    /// A tracker for frames of the camera `calib`.
    pub fn new(calib: Calibration, config: TrackerConfig) -> Self {
        Self { calib, config }
    }

    /// The settings.
    pub fn config(&self) -> &TrackerConfig {
        &self.config
    }

    /// Blobs of every configured colour in an HSV frame, in the thesis' order of steps.
    fn blobs(&self, hsv: &Mat) -> opencv::Result<Vec<(String, Vec<Blob>)>> {
        let kernel = imgproc::get_structuring_element(imgproc::MORPH_RECT, core::Size::new(3, 3), Point::new(-1, -1))?;
        let mut out = Vec::with_capacity(self.config.colours.len());
        let (mut mask, mut eroded, mut edges) = (Mat::default(), Mat::default(), Mat::default());
        for range in &self.config.colours {
            colour_mask(hsv, range, &mut mask)?;
            imgproc::erode(
                &mask,
                &mut eroded,
                &kernel,
                Point::new(-1, -1),
                self.config.erode_iterations,
                core::BORDER_CONSTANT,
                imgproc::morphology_default_border_value()?,
            )?;
            imgproc::canny(&eroded, &mut edges, 50.0, 150.0, 3, false)?;
            let mut contours: Vector<Vector<Point>> = Vector::new();
            imgproc::find_contours(
                &edges,
                &mut contours,
                imgproc::RETR_EXTERNAL,
                imgproc::CHAIN_APPROX_NONE,
                Point::new(0, 0),
            )?;
            // Canny's edge loops are not always closed, so a contour's own polygon moments
            // can collapse; the blob's moments are taken from the eroded mask inside the
            // contour's bounding box instead (binary image moments: area and centroid).
            // Open edge loops, noise and shading can also split one blob into several
            // contours: merge contours whose boxes come within `merge_gap_px`, then
            // measure each merged box once.
            let mut rects: Vec<core::Rect> = Vec::new();
            for c in contours.iter() {
                // Canny puts a binary blob's edge just outside it on some sides and just
                // inside on others (and may miss the tip of a one-pixel line): grown by a
                // pixel, the box holds the whole eroded blob the edge outlines.
                let mut r = grow(imgproc::bounding_rect(&c)?, 1, 1, hsv.cols(), hsv.rows());
                while let Some(i) = rects.iter().position(|q| near(q, &r, self.config.merge_gap_px)) {
                    r |= rects.swap_remove(i);
                }
                rects.push(r);
            }
            let mut blobs: Vec<Blob> = Vec::new();
            for rect in rects {
                let roi = Mat::roi(&eroded, rect)?;
                let m = imgproc::moments(&roi, true)?;
                let area = m.m00;
                if area < self.config.min_area_px || area > self.config.max_area_px {
                    continue;
                }
                blobs.push(Blob {
                    u: rect.x as f64 + m.m10 / m.m00,
                    v: rect.y as f64 + m.m01 / m.m00,
                    area,
                });
            }
            blobs.sort_by(|a, b| a.u.total_cmp(&b.u).then(a.v.total_cmp(&b.v)));
            out.push((range.name.clone(), blobs));
        }
        Ok(out)
    }

    /// Tracks one frame of `width x height` pixels (3 bytes each, `format` order). The
    /// buffer is wrapped by an OpenCV `Mat` without copying.
    pub fn track(&self, pixels: &[u8], width: u32, height: u32, format: PixelFormat) -> Result<Detections, TrackError> {
        self.check_frame(pixels, width, height)?;
        let frame = Mat::new_rows_cols_with_bytes::<Vec3b>(height as i32, width as i32, pixels)?;
        let mut hsv = Mat::default();
        let code = match format {
            PixelFormat::Rgb8 => imgproc::COLOR_RGB2HSV,
            PixelFormat::Bgr8 => imgproc::COLOR_BGR2HSV,
        };
        imgproc::cvt_color(&frame, &mut hsv, code, 0)?;
        let blobs = self.blobs(&hsv)?;
        Ok(self.associate(&blobs)?)
    }

    /// Refuses a frame that is empty, not `width x height x 3` bytes, or not the calibrated size.
    pub(crate) fn check_frame(&self, pixels: &[u8], width: u32, height: u32) -> Result<(), TrackError> {
        if width == 0 || height == 0 || pixels.is_empty() {
            return Err(TrackError::Empty);
        }
        let need = width as usize * height as usize * 3;
        if pixels.len() != need {
            return Err(TrackError::BufferSize {
                got: pixels.len(),
                width,
                height,
                need,
            });
        }
        let [cw, ch] = self.calib.image_size;
        if (width, height) != (cw, ch) {
            return Err(TrackError::WrongSize {
                width,
                height,
                cal_width: cw,
                cal_height: ch,
            });
        }
        Ok(())
    }

    /// Reads each robot's code from the dots at its pattern's slots; dots no robot claims
    /// are reported as objects.
    fn decode_patterns(
        &self,
        layout: &crate::PatternLayout,
        blobs: &[(String, Vec<Blob>)],
        out: &mut Detections,
    ) -> opencv::Result<()> {
        let mut dots: Vec<(usize, Blob, [f64; 2])> = Vec::new();
        for (digit, colour) in layout.dot_colours.iter().enumerate() {
            for (_, list) in blobs.iter().filter(|(n, _)| n == colour) {
                let px: Vec<[f64; 2]> = list.iter().map(|b| [b.u, b.v]).collect();
                let world = self.calib.pixels_to_plane(&px, self.config.robot_height)?;
                dots.extend(list.iter().zip(world).filter_map(|(b, w)| w.map(|w| (digit, *b, w))));
            }
        }
        let mut used = vec![false; dots.len()];
        for robot in &mut out.robots {
            let mut digits = Vec::with_capacity(layout.dot_offsets.len());
            let mut claimed = Vec::new();
            for k in 0..layout.dot_offsets.len() {
                let at = layout.slot_position(k, robot.x, robot.y, robot.psi);
                let nearest = dots
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| !used[*i])
                    .map(|(i, d)| (i, d.0, (d.2[0] - at[0]).hypot(d.2[1] - at[1])))
                    .filter(|(_, _, dist)| *dist <= layout.tolerance)
                    .min_by(|a, b| a.2.total_cmp(&b.2));
                if let Some((i, digit, _)) = nearest {
                    digits.push(digit);
                    claimed.push(i);
                }
            }
            // Dots near a robot are its own even when a slot is missing.
            for &i in &claimed {
                used[i] = true;
            }
            if digits.len() == layout.dot_offsets.len() {
                robot.pattern = Some(layout.code(&digits));
            }
        }
        for (digit, b, w) in dots.iter().zip(&used).filter(|(_, u)| !**u).map(|(d, _)| d) {
            out.objects.push(ObjectDetection {
                colour: layout.dot_colours[*digit].clone(),
                x: w[0],
                y: w[1],
                u: b.u,
                v: b.v,
                area_px: b.area,
                kind: object_kind::DOT_WITHOUT_ROBOT.into(),
            });
        }
        Ok(())
    }

    /// Pairs heading markers with centre markers and maps everything to the world.
    pub(crate) fn associate(&self, blobs: &[(String, Vec<Blob>)]) -> opencv::Result<Detections> {
        let cfg = &self.config;
        let world = |b: &[Blob], h: f64| -> opencv::Result<Vec<Option<[f64; 2]>>> {
            let px: Vec<[f64; 2]> = b.iter().map(|b| [b.u, b.v]).collect();
            self.calib.pixels_to_plane(&px, h)
        };
        let heading: Vec<Blob> = blobs
            .iter()
            .filter(|(n, _)| *n == cfg.heading_colour)
            .flat_map(|(_, b)| b.clone())
            .collect();
        let heading_world = world(&heading, cfg.robot_height)?;
        let mut heading_used = vec![false; heading.len()];
        let mut out = Detections::default();
        let is_dot = |n: &String| cfg.pattern.as_ref().is_some_and(|p| p.dot_colours.contains(n));
        for (name, list) in blobs.iter().filter(|(n, _)| *n != cfg.heading_colour && !is_dot(n)) {
            let is_robot = cfg.robot_colours.contains(name);
            let height = if is_robot {
                cfg.robot_height
            } else {
                cfg.object_heights.get(name).copied().unwrap_or(cfg.object_height)
            };
            for (b, w) in list.iter().zip(world(list, height)?) {
                let Some(w) = w else { continue };
                let nearest = heading_world
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| is_robot && !heading_used[*i])
                    .filter_map(|(i, h)| h.map(|h| (i, h, (h[0] - w[0]).hypot(h[1] - w[1]))))
                    .filter(|(_, _, d)| *d <= cfg.max_heading_distance)
                    .min_by(|a, b| a.2.total_cmp(&b.2));
                match nearest {
                    Some((i, h, _)) => {
                        heading_used[i] = true;
                        out.robots.push(RobotDetection {
                            colour: name.clone(),
                            x: w[0],
                            y: w[1],
                            psi: (h[1] - w[1]).atan2(h[0] - w[0]),
                            u: b.u,
                            v: b.v,
                            pattern: None,
                        });
                    }
                    None => {
                        // A robot colour without a heading marker is an object of that
                        // colour (an obstacle, a target) as far as the camera can tell:
                        // mapped on the objects' plane, not the robots'.
                        let w = if is_robot {
                            let h = cfg.object_heights.get(name).copied().unwrap_or(cfg.object_height);
                            world(std::slice::from_ref(b), h)?[0].unwrap_or(w)
                        } else {
                            w
                        };
                        out.objects.push(ObjectDetection {
                            colour: name.clone(),
                            x: w[0],
                            y: w[1],
                            u: b.u,
                            v: b.v,
                            area_px: b.area,
                            kind: if is_robot {
                                object_kind::NO_HEADING_MARKER.into()
                            } else {
                                object_kind::OBJECT.into()
                            },
                        })
                    }
                }
            }
        }
        if let Some(layout) = &cfg.pattern {
            self.decode_patterns(layout, blobs, &mut out)?;
        }
        for (i, b) in heading.iter().enumerate().filter(|(i, _)| !heading_used[*i]) {
            if let Some(w) = heading_world[i] {
                out.objects.push(ObjectDetection {
                    colour: cfg.heading_colour.clone(),
                    x: w[0],
                    y: w[1],
                    u: b.u,
                    v: b.v,
                    area_px: b.area,
                    kind: object_kind::HEADING_WITHOUT_CENTRE.into(),
                });
            }
        }
        Ok(out)
    }
}
