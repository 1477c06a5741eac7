//! A frame's ROIs as Foxglove image annotations (`foxglove_msgs/msg/ImageAnnotations`): one
//! closed outline per ROI region and a label with its id and the centre's angles in degrees,
//! so a log opened in Foxglove shows the boxes over the image.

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

/// The annotations of `frame` with its blocks `b` (angles for the labels), into `out`
/// (cleared first; its vectors are reused).
pub fn annotations_into(frame: &EncodedFrame, b: &BlockView<'_>, out: &mut ImageAnnotations) {
    out.circles.clear();
    out.points.clear();
    out.texts.clear();
    let stamp = frame.header.stamp;
    for (i, r) in frame.rois().iter().enumerate() {
        out.points.push(PointsAnnotation {
            timestamp: stamp,
            r#type: LINE_LOOP,
            points: vec![
                point(r.x_min, r.y_min),
                point(r.x_max, r.y_min),
                point(r.x_max, r.y_max),
                point(r.x_min, r.y_max),
            ],
            outline_color: OUTLINE,
            outline_colors: Vec::new(),
            fill_color: Color::default(),
            thickness: 2.0,
        });
        let centre = b.angles.get(i * 10..i * 10 + 2).unwrap_or(&[]);
        let text = match centre {
            [tx, ty] => format!(
                "{} ({:.1}°, {:.1}°)",
                r.id,
                f64::from(*tx).to_degrees(),
                f64::from(*ty).to_degrees()
            ),
            _ => r.id.clone(),
        };
        out.texts.push(TextAnnotation {
            timestamp: stamp,
            position: point(r.x_min, r.y_min - 4.0),
            text,
            font_size: 14.0,
            text_color: TEXT,
            background_color: TEXT_BACKGROUND,
        });
    }
}
