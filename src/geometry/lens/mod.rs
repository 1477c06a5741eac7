//! Lenses as modules: one per distortion model, each with its exact inverse and the table
//! that starts its many-point solves, behind the one interface `Lens` (undistort a point,
//! a row, many lanes; whether rays have `z = 1`; the fold radius). `CameraModel` holds a
//! `Lens` and the encoders ask it, never which model it is, so a new model is a new module
//! and one arm in each method here.
//!
//! OpenCV's models map an ideal normalised point to a distorted one; we need the inverse. A
//! fixed number of fixed-point iterations (what `cv::undistortPoints` does) is not exact for
//! strong distortion, so each model solves with safeguarded Newton iterations to machine
//! precision. A strong barrel lens folds over: past some radius the distorted radius shrinks
//! again, and distorted points beyond the fold have no physical inverse. Each model finds its
//! fold once, at construction; points beyond it are mapped to the fold's edge and reported
//! as outside the model's domain (SPEC §2).

mod equidistant;
mod guess_table;
mod lanes;
mod radial_tangential;
mod solve;
mod theta_table;

pub use equidistant::{Equidistant, sin_cos_half_turn};
pub use guess_table::GuessTable;
pub use lanes::{PointLanes, RayRows, Undistorted};
pub use radial_tangential::RadialTangential;

/// A camera's lens, as its CameraInfo's `distortion_model` and D name it.
#[derive(Debug, Clone)]
pub enum Lens {
    /// No distortion: the ray is `(x, y, 1)`.
    Pinhole,
    /// `plumb_bob`, `rational_polynomial`, with the Newton starts of its image.
    RadialTangential {
        model: RadialTangential,
        guess: GuessTable,
    },
    /// `equidistant` (fisheye); rays are unit vectors and may point backwards.
    Equidistant(Equidistant),
}

impl Lens {
    /// The lens of model `name` with coefficients `d` (already validated), for an image of
    /// `size` whose pixels `normalise` maps to normalised distorted coordinates.
    pub fn new(
        name: &str,
        d: &[f64],
        size: (u32, u32),
        normalise: impl Fn(f64, f64) -> (f64, f64),
    ) -> Self {
        match name {
            "equidistant" | "fisheye" => Lens::Equidistant(Equidistant::new(d)),
            _ => {
                let model = RadialTangential::new(d);
                let guess = GuessTable::new(&model, size, normalise);
                Lens::RadialTangential { model, guess }
            }
        }
    }

    /// The ray of the distorted normalised point `(xd, yd)`, which is published pixel
    /// `(u, v)` (where a table starts the solve).
    #[inline]
    pub fn undistort(&self, xd: f64, yd: f64, u: f64, v: f64) -> Undistorted {
        match self {
            Lens::Pinhole => Undistorted {
                ray: [xd, yd, 1.0],
                in_domain: true,
            },
            Lens::RadialTangential { model, guess } => {
                model.undistort_from(xd, yd, guess.guess(u, v))
            }
            Lens::Equidistant(m) => m.undistort(xd, yd),
        }
    }

    /// The rays of one row of pixels `(us[j], v)` whose distorted normalised coordinates
    /// `rows.xd`, `rows.yd` hold, into `rows.x`, `rows.y`, `rows.z`, `rows.in_domain`.
    /// Returns the number beyond the fold.
    #[inline(always)]
    pub fn undistort_row(&self, us: &[f64], v: f64, rows: &mut RayRows) -> u32 {
        match self {
            Lens::Pinhole => {
                rows.x.copy_from_slice(&rows.xd);
                rows.y.copy_from_slice(&rows.yd);
                rows.z.fill(1.0);
                rows.in_domain.fill(true);
                0
            }
            Lens::RadialTangential { model, guess } => {
                guess.guess_row(us, v, rows);
                rows.z.fill(1.0);
                let RayRows {
                    xd,
                    yd,
                    x,
                    y,
                    in_domain,
                    ..
                } = rows;
                model.undistort_lanes(xd, yd, x, y, in_domain)
            }
            Lens::Equidistant(m) => {
                let RayRows {
                    xd,
                    yd,
                    x,
                    y,
                    z,
                    in_domain,
                    ..
                } = rows;
                m.undistort_lanes(xd, yd, [x, y, z], in_domain)
            }
        }
    }

    /// The rays of pixels `(us[j], vs[j])` whose distorted normalised coordinates `out.xd`,
    /// `out.yd` hold (`z` is left alone when rays have `z = 1`). `None` for a pinhole lens
    /// (nothing to solve); else the number beyond the fold.
    #[inline(always)]
    pub fn undistort_lanes(&self, us: &[f64], vs: &[f64], out: PointLanes<'_>) -> Option<u32> {
        let PointLanes {
            xd,
            yd,
            x,
            y,
            z,
            in_domain,
        } = out;
        match self {
            Lens::Pinhole => None,
            Lens::RadialTangential { model, guess } => {
                guess.guess_lanes(us, vs, x, y);
                Some(model.undistort_lanes(xd, yd, x, y, in_domain))
            }
            Lens::Equidistant(m) => Some(m.undistort_lanes(xd, yd, [x, y, z], in_domain)),
        }
    }

    /// Whether every ray is `(x, y, 1)`: angles are then `atan(x)`, `atan(y)`; otherwise
    /// they are `atan2(x, z)`, `atan2(y, z)`.
    pub fn rays_have_unit_z(&self) -> bool {
        match self {
            Lens::Pinhole | Lens::RadialTangential { .. } => true,
            Lens::Equidistant(_) => false,
        }
    }

    /// The distorted normalised radius of the fold (infinite when the lens has none).
    pub fn fold_radius(&self) -> f64 {
        match self {
            Lens::Pinhole => f64::INFINITY,
            Lens::RadialTangential { model, .. } => model.fold_radius(),
            Lens::Equidistant(m) => m.fold_radius(),
        }
    }

    pub fn is_pinhole(&self) -> bool {
        matches!(self, Lens::Pinhole)
    }
}
