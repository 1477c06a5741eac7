//! The demo's picture: the KPE field of a camera, two look-alike boxes, and their sparse
//! encodings side by side. Draws into an RGB buffer; writing the PNG is the caller's job.

use crate::encoding::{EncodingParams, encode_sparse};
use crate::geometry::{CameraModel, PixelBox};

/// An RGB8 image.
pub struct Canvas {
    pub width: usize,
    pub height: usize,
    pub rgb: Vec<u8>,
}

impl Canvas {
    fn new(width: usize, height: usize, fill: [u8; 3]) -> Self {
        let mut rgb = Vec::with_capacity(width * height * 3);
        for _ in 0..width * height {
            rgb.extend_from_slice(&fill);
        }
        Self { width, height, rgb }
    }

    fn put(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            let i = (y as usize * self.width + x as usize) * 3;
            self.rgb[i..i + 3].copy_from_slice(&c);
        }
    }

    fn rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: [u8; 3]) {
        for y in y0..y1 {
            for x in x0..x1 {
                self.put(x, y, c);
            }
        }
    }

    fn outline(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, t: i64, c: [u8; 3]) {
        self.rect(x0 - t, y0 - t, x1 + t, y0, c);
        self.rect(x0 - t, y1, x1 + t, y1 + t, c);
        self.rect(x0 - t, y0, x0, y1, c);
        self.rect(x1, y0, x1 + t, y1, c);
    }

    /// Text in a 3x5 pixel font scaled by `s` (upper-case letters, digits and a few signs).
    fn text(&mut self, x: i64, y: i64, s: i64, text: &str, c: [u8; 3]) {
        for (n, ch) in text.chars().enumerate() {
            let rows = glyph(ch);
            for (r, bits) in rows.iter().enumerate() {
                for col in 0..3 {
                    if bits & (0b100 >> col) != 0 {
                        let (px, py) = (x + (n as i64 * 4 + col) * s, y + r as i64 * s);
                        self.rect(px, py, px + s, py + s, c);
                    }
                }
            }
        }
    }
}

/// A 3x5 bitmap font, drawn by us for the few labels the picture needs.
fn glyph(c: char) -> [u8; 5] {
    match c.to_ascii_uppercase() {
        'A' => [0b010, 0b101, 0b111, 0b101, 0b101],
        'B' => [0b110, 0b101, 0b110, 0b101, 0b110],
        'C' => [0b011, 0b100, 0b100, 0b100, 0b011],
        'D' => [0b110, 0b101, 0b101, 0b101, 0b110],
        'E' => [0b111, 0b100, 0b110, 0b100, 0b111],
        'F' => [0b111, 0b100, 0b110, 0b100, 0b100],
        'G' => [0b011, 0b100, 0b101, 0b101, 0b011],
        'H' => [0b101, 0b101, 0b111, 0b101, 0b101],
        'I' => [0b111, 0b010, 0b010, 0b010, 0b111],
        'K' => [0b101, 0b101, 0b110, 0b101, 0b101],
        'L' => [0b100, 0b100, 0b100, 0b100, 0b111],
        'M' => [0b101, 0b111, 0b111, 0b101, 0b101],
        'N' => [0b110, 0b101, 0b101, 0b101, 0b101],
        'O' => [0b010, 0b101, 0b101, 0b101, 0b010],
        'P' => [0b110, 0b101, 0b110, 0b100, 0b100],
        'R' => [0b110, 0b101, 0b110, 0b101, 0b101],
        'S' => [0b011, 0b100, 0b010, 0b001, 0b110],
        'T' => [0b111, 0b010, 0b010, 0b010, 0b010],
        'U' => [0b101, 0b101, 0b101, 0b101, 0b111],
        'V' => [0b101, 0b101, 0b101, 0b101, 0b010],
        'W' => [0b101, 0b101, 0b111, 0b111, 0b101],
        'X' => [0b101, 0b101, 0b010, 0b101, 0b101],
        'Y' => [0b101, 0b101, 0b010, 0b010, 0b010],
        'Z' => [0b111, 0b001, 0b010, 0b100, 0b111],
        'J' => [0b001, 0b001, 0b001, 0b101, 0b010],
        'Q' => [0b010, 0b101, 0b101, 0b110, 0b011],
        ',' => [0, 0, 0, 0b010, 0b100],
        '0' => [0b111, 0b101, 0b101, 0b101, 0b111],
        '1' => [0b010, 0b110, 0b010, 0b010, 0b111],
        '2' => [0b110, 0b001, 0b010, 0b100, 0b111],
        '3' => [0b110, 0b001, 0b010, 0b001, 0b110],
        '4' => [0b101, 0b101, 0b111, 0b001, 0b001],
        '5' => [0b111, 0b100, 0b110, 0b001, 0b110],
        '6' => [0b011, 0b100, 0b111, 0b101, 0b111],
        '7' => [0b111, 0b001, 0b010, 0b010, 0b010],
        '8' => [0b111, 0b101, 0b111, 0b101, 0b111],
        '9' => [0b111, 0b101, 0b111, 0b001, 0b110],
        '.' => [0, 0, 0, 0, 0b010],
        '-' => [0, 0, 0b111, 0, 0],
        '+' => [0, 0b010, 0b111, 0b010, 0],
        '=' => [0, 0b111, 0, 0b111, 0],
        ':' => [0, 0b010, 0, 0b010, 0],
        '(' => [0b001, 0b010, 0b010, 0b010, 0b001],
        ')' => [0b100, 0b010, 0b010, 0b010, 0b100],
        _ => [0; 5],
    }
}

/// Hue (0..1) to RGB at full saturation.
fn hue(h: f64) -> [f64; 3] {
    let h6 = (h.rem_euclid(1.0)) * 6.0;
    let x = 1.0 - (h6 % 2.0 - 1.0).abs();
    match h6 as u32 {
        0 => [1.0, x, 0.0],
        1 => [x, 1.0, 0.0],
        2 => [0.0, 1.0, x],
        3 => [0.0, x, 1.0],
        4 => [x, 0.0, 1.0],
        _ => [1.0, 0.0, x],
    }
}

/// Diverging blue-white-red for a value in [-1, 1].
fn diverging(v: f32) -> [u8; 3] {
    let v = v.clamp(-1.0, 1.0);
    let (r, g, b) = if v >= 0.0 {
        (1.0, 1.0 - 0.8 * v, 1.0 - 0.85 * v)
    } else {
        (1.0 + 0.85 * v, 1.0 + 0.6 * v, 1.0)
    };
    [(r * 255.0) as u8, (g * 255.0) as u8, (b * 255.0) as u8]
}

/// Where the picture's parts sit.
struct Layout {
    /// Field size, in picture pixels.
    w: usize,
    h: usize,
    /// Left edge and top of the field, top of the code strips.
    ox: i64,
    field_y: usize,
    strip_y: usize,
    scale: usize,
}

const CELL_W: usize = 8;

/// Draws the field of `model` (downscaled by `scale`), boxes `a` and `b`, and their sparse
/// encodings under `params`.
pub fn encoding_picture(
    model: &CameraModel,
    a: &PixelBox,
    b: &PixelBox,
    params: &EncodingParams,
    scale: usize,
) -> Canvas {
    let (w, h) = (
        model.width() as usize / scale,
        model.height() as usize / scale,
    );
    let strip_w = (params.sparse_len() * CELL_W).max(w);
    let l = Layout {
        w,
        h,
        ox: 20,
        field_y: 30,
        strip_y: 30 + h + 30,
        scale,
    };
    let mut c = Canvas::new(strip_w.max(w) + 40, l.strip_y + 2 * 50 + 20, [24, 24, 28]);
    c.text(
        20,
        10,
        2,
        "KPE FIELD, FISHEYE CAMERA: HUE = VIEW DIRECTION, LINES EVERY 15 DEG",
        [230, 230, 230],
    );
    draw_field(&mut c, model, &l);
    let codes =
        [("A", a), ("B", b)].map(|(label, bx)| box_code(&mut c, model, params, &l, label, bx));
    // The two sparse encodings as rows of cells: same-looking crops, different codes.
    for (row, (label, sparse, caption)) in codes.iter().enumerate() {
        let y = l.strip_y + row * 50;
        c.text(20, y as i64 + 2, 2, caption, [230, 230, 230]);
        c.text(4, y as i64 + 22, 3, label, [255, 255, 255]);
        for (i, v) in sparse.iter().enumerate() {
            let x = 20 + (i * CELL_W) as i64;
            c.rect(
                x,
                y as i64 + 18,
                x + CELL_W as i64 - 1,
                y as i64 + 44,
                diverging(*v),
            );
        }
    }
    c
}

/// The field: hue from the direction of (theta_x, theta_y), brightness from its size, dark
/// lines on theta_x or theta_y multiples of 15 degrees, grey outside the lens's domain.
fn draw_field(c: &mut Canvas, model: &CameraModel, l: &Layout) {
    let step = 15f64.to_radians();
    let px_angle = 1.2 * (l.scale as f64) / model.fx();
    let near = |t: f64| (t / step - (t / step).round()).abs() * step < px_angle;
    for py in 0..l.h {
        for px in 0..l.w {
            let (u, v) = ((px * l.scale) as f64 + 0.5, (py * l.scale) as f64 + 0.5);
            let ray = model.ray(u, v);
            let (tx, ty) = ray.angles();
            let mag = (tx * tx + ty * ty).sqrt() / std::f64::consts::PI;
            let base = hue(ty.atan2(tx) / std::f64::consts::TAU);
            let light = 0.35 + 0.65 * mag.min(1.0);
            let mut col = base.map(|ch| (0.25 + 0.75 * ch) * light);
            if near(tx) || near(ty) {
                col = col.map(|ch| ch * 0.35);
            }
            if !ray.in_domain {
                col = [0.3, 0.3, 0.3];
            }
            c.put(
                l.ox + px as i64,
                (l.field_y + py) as i64,
                col.map(|ch| (ch * 255.0) as u8),
            );
        }
    }
}

/// Outlines one box on the field and returns its label, sparse encoding and caption.
fn box_code<'a>(
    c: &mut Canvas,
    model: &CameraModel,
    params: &EncodingParams,
    l: &Layout,
    label: &'a str,
    bx: &PixelBox,
) -> (&'a str, Vec<f32>, String) {
    let s = l.scale as f64;
    let (x0, y0, x1, y1) = (
        (bx.x_min / s) as i64 + l.ox,
        (bx.y_min / s) as i64 + l.field_y as i64,
        (bx.x_max / s) as i64 + l.ox,
        (bx.y_max / s) as i64 + l.field_y as i64,
    );
    c.outline(x0, y0, x1, y1, 2, [255, 255, 255]);
    c.text(x0 + 4, y0 + 4, 4, label, [255, 255, 255]);
    let mut angles = [0.0f32; 10];
    let mut sparse = vec![0.0f32; params.sparse_len()];
    let _ = encode_sparse(model, bx, params, &mut angles, &mut sparse);
    let deg = |r: f32| r.to_degrees().round() as i32;
    let caption = format!(
        "{label}: SAME SIZE CROP AT THETA X {:+} Y {:+} DEG. SPARSE KPE (80 VALUES):",
        deg(angles[0]),
        deg(angles[1])
    );
    (label, sparse, caption)
}
