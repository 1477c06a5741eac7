//! A frame's ROIs as Foxglove image annotations (`foxglove_msgs/msg/ImageAnnotations`): one
//! closed outline per ROI region and a label with its id and the centre's angles in degrees,
//! so a log opened in Foxglove shows the boxes over the image.

use std::fmt::Write as _;

use super::cdr_writer::CdrWriter;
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
            label.text.push_str(" (");
            push_one_decimal(&mut label.text, f64::from(*tx).to_degrees());
            label.text.push_str("°, ");
            push_one_decimal(&mut label.text, f64::from(*ty).to_degrees());
            label.text.push_str("°)");
        }
    }
}

/// `notes` as CDR into `buf`, the bytes `msgs::encode_into` gives, without serde's walk
/// (which was 3 % of a replay's time).
pub fn annotations_cdr_into(notes: &ImageAnnotations, buf: &mut Vec<u8>) {
    let mut w = CdrWriter::start(buf);
    let point = |w: &mut CdrWriter<'_>, p: &Point2| {
        w.f64(p.x);
        w.f64(p.y);
    };
    let color = |w: &mut CdrWriter<'_>, c: &Color| {
        for v in [c.r, c.g, c.b, c.a] {
            w.f64(v);
        }
    };
    w.u32(notes.circles.len() as u32);
    for c in &notes.circles {
        w.time(&c.timestamp);
        point(&mut w, &c.position);
        w.f64(c.diameter);
        w.f64(c.thickness);
        color(&mut w, &c.fill_color);
        color(&mut w, &c.outline_color);
    }
    w.u32(notes.points.len() as u32);
    for p in &notes.points {
        w.time(&p.timestamp);
        w.u8(p.r#type);
        w.u32(p.points.len() as u32);
        p.points.iter().for_each(|q| point(&mut w, q));
        color(&mut w, &p.outline_color);
        w.u32(p.outline_colors.len() as u32);
        p.outline_colors.iter().for_each(|c| color(&mut w, c));
        color(&mut w, &p.fill_color);
        w.f64(p.thickness);
    }
    w.u32(notes.texts.len() as u32);
    for t in &notes.texts {
        w.time(&t.timestamp);
        point(&mut w, &t.position);
        w.string(&t.text);
        w.f64(t.font_size);
        color(&mut w, &t.text_color);
        color(&mut w, &t.background_color);
    }
}

/// Appends `x` as `format!("{x:.1}")` does, the same characters for every `f64`. A replay
/// writes two per ROI, and `fmt`'s exact float formatting was 3.4 % of a replay's time.
/// Where `x * 10` is within 1e-6 of a tie between two digits the product's rounding could
/// decide the digit, so those (and anything not a modest finite number) go through `fmt`.
fn push_one_decimal(out: &mut String, x: f64) {
    let tenths = x * 10.0;
    // Below 2^30 the product is off by at most 1.2e-7, and the fraction is exact.
    let fraction = (tenths - tenths.trunc()).abs();
    // NaN fails the first test as well.
    let modest = tenths.abs() < (1u64 << 30) as f64;
    if !modest || (fraction - 0.5).abs() <= 1e-6 {
        // Writing into a String cannot fail.
        let _ = write!(out, "{x:.1}");
        return;
    }
    let n = tenths.abs().round() as u64; // below 2^30 + 1: exact
    if x.is_sign_negative() {
        out.push('-');
    }
    let _ = write!(out, "{}", n / 10);
    out.push('.');
    out.push(char::from(b'0' + (n % 10) as u8));
}

#[cfg(test)]
mod tests {
    use super::{annotations_cdr_into, push_one_decimal};

    fn both(x: f64) {
        let mut fast = String::new();
        push_one_decimal(&mut fast, x);
        assert_eq!(fast, format!("{x:.1}"), "{x:e} ({:#x})", x.to_bits());
    }

    #[test]
    fn annotations_cdr_is_what_serde_writes() {
        use crate::msgs::builtin_interfaces::Time;
        use crate::msgs::foxglove_msgs::{CircleAnnotation, ImageAnnotations, PointsAnnotation};
        use crate::msgs::foxglove_msgs::{Color, Point2, TextAnnotation};
        let c = |k: f64| Color {
            r: k,
            g: k + 0.25,
            b: -k,
            a: 0.5,
        };
        let t = |k: i32| Time {
            sec: -k,
            nanosec: 7 + k as u32,
        };
        let p = |k: f64| Point2 { x: k, y: 2.0 * k };
        // Every field set, sequences of zero, one and several, and texts of every length
        // modulo 4 (they move the alignment of what follows).
        let mut notes = ImageAnnotations::default();
        let mut hand = Vec::new();
        let mut serde = Vec::new();
        for n in 0..6usize {
            let k = n as f64;
            notes.circles.push(CircleAnnotation {
                timestamp: t(n as i32),
                position: p(k),
                diameter: k + 0.5,
                thickness: 1.5,
                fill_color: c(k),
                outline_color: c(-k),
            });
            notes.points.push(PointsAnnotation {
                timestamp: t(3),
                r#type: n as u8,
                points: (0..n).map(|i| p(i as f64)).collect(),
                outline_color: c(1.0),
                outline_colors: (0..n % 3).map(|i| c(i as f64)).collect(),
                fill_color: c(2.0),
                thickness: k,
            });
            notes.texts.push(TextAnnotation {
                timestamp: t(5),
                position: p(-k),
                text: "é°x".repeat(n) + &"a".repeat(n % 4),
                font_size: 14.0,
                text_color: c(0.1),
                background_color: c(0.2),
            });
            annotations_cdr_into(&notes, &mut hand);
            crate::msgs::encode_into(&notes, &mut serde).expect("serde");
            assert_eq!(hand, serde, "{n} of each");
            annotations_cdr_into(&ImageAnnotations::default(), &mut hand);
            crate::msgs::encode_into(&ImageAnnotations::default(), &mut serde).expect("serde");
            assert_eq!(hand, serde, "none");
        }
    }

    #[test]
    fn one_decimal_is_what_fmt_writes() {
        for x in [
            0.0,
            -0.0,
            0.04,
            -0.04,
            0.05,
            -0.05,
            0.25,
            0.35,
            0.45,
            0.95,
            -0.95,
            9.95,
            99.95,
            179.95,
            -179.95,
            1e-300,
            -1e-300,
            5e-324,
            1e9,
            -1e9,
            1.5e8,
            1e300,
            f64::MAX,
            f64::MIN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ] {
            both(x);
        }
        // Every tie k / 20 and its neighbours a few ulps away, and a spread of others.
        for k in -4000i64..4000 {
            let tie = k as f64 / 20.0;
            let mut up = tie;
            let mut down = tie;
            for _ in 0..4 {
                both(up);
                both(down);
                up = up.next_up();
                down = down.next_down();
            }
        }
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..200_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let unit = (state >> 11) as f64 / (1u64 << 53) as f64;
            both((unit - 0.5) * 400.0);
            both((unit - 0.5) * 1e6);
            both(f64::from_bits(state)); // any bit pattern at all
        }
    }
}
