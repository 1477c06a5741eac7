//! A frame's ROIs as Foxglove image annotations (`foxglove_msgs/msg/ImageAnnotations`): one
//! closed outline per ROI region and a label with its id and the centre's angles in degrees,
//! so a log opened in Foxglove shows the boxes over the image.

use std::fmt::Write as _;

use super::encoded_frame::{BlockView, EncodedFrame};
use crate::msgs::foxglove_msgs::{
    Color, ImageAnnotations, LINE_LOOP, Point2, PointsAnnotation, TextAnnotation,
};

const OUTLINE: Color = Color {
    r: 0.1,
    g: 0.9,
    b: 0.3,
    a: 1.0,
};
const TEXT: Color = Color {
    r: 1.0,
    g: 1.0,
    b: 1.0,
    a: 1.0,
};
const TEXT_BACKGROUND: Color = Color {
    r: 0.0,
    g: 0.0,
    b: 0.0,
    a: 0.6,
};

/// ROS pixel coordinates (pixel centres at integers) as Foxglove's (origin at the top-left
/// corner of the top-left pixel).
fn point(u: f64, v: f64) -> Point2 {
    Point2 {
        x: u + 0.5,
        y: v + 0.5,
    }
}

/// The annotations of `frame` with its blocks `b` (angles for the labels), into `out`. Its
/// vectors, and each outline's points and each label's text, are reused from the previous
/// frame, so a frame with no more ROIs than the last allocates nothing.
pub fn annotations_into(frame: &EncodedFrame, b: &BlockView<'_>, out: &mut ImageAnnotations) {
    out.circles.clear();
    let stamp = frame.header.stamp;
    let rois = frame.rois();
    out.points.truncate(rois.len());
    out.texts.truncate(rois.len());
    for (i, r) in rois.iter().enumerate() {
        if out.points.len() == i {
            out.points.push(PointsAnnotation {
                timestamp: stamp,
                r#type: LINE_LOOP,
                points: Vec::with_capacity(4),
                outline_color: OUTLINE,
                outline_colors: Vec::new(),
                fill_color: Color::default(),
                thickness: 2.0,
            });
            out.texts.push(TextAnnotation {
                timestamp: stamp,
                position: point(0.0, 0.0),
                text: String::new(),
                font_size: 14.0,
                text_color: TEXT,
                background_color: TEXT_BACKGROUND,
            });
        }
        let (Some(outline), Some(label)) = (out.points.get_mut(i), out.texts.get_mut(i)) else {
            continue; // both were just made as long as `i`
        };
        outline.timestamp = stamp;
        outline.points.clear();
        outline.points.extend([
            point(r.x_min, r.y_min),
            point(r.x_max, r.y_min),
            point(r.x_max, r.y_max),
            point(r.x_min, r.y_max),
        ]);
        label.timestamp = stamp;
        label.position = point(r.x_min, r.y_min - 4.0);
        label.text.clear();
        label.text.push_str(&r.id);
        if let [tx, ty] = b.angles.get(i * 10..i * 10 + 2).unwrap_or(&[]) {
            // Writing into a String cannot fail.
            let _ = write!(
                label.text,
                " ({:.1}°, {:.1}°)",
                f64::from(*tx).to_degrees(),
                f64::from(*ty).to_degrees()
            );
        }
    }
}
