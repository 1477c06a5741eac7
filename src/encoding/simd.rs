//! `Isa`: which compiled variant of the hot loops runs, chosen once when a pipeline is made
//! (`Isa::best`: AVX2 when the CPU has it) and carried to the encoders in
//! `EncodingParams::isa` and `CropScratch::isa`, so nothing reads a global. A test or a
//! benchmark sets `Isa::PORTABLE` to run both side by side. The variants are the same source
//! with the same IEEE operations (Rust never fuses multiply-adds on its own), so results are
//! bit-identical; `isa_variants!` writes the dispatch once, and the hand-written intrinsics
//! live in `encoding::kernels`, a module per instruction set.

/// An instruction set the hot loops may use. Holding `Isa` with AVX2 means the CPU has it:
/// the only ways to get one check (`best`, `avx2`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Isa(Level);

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Level {
    Portable,
    Avx2,
}

impl Isa {
    /// The portable build: every CPU of the target.
    pub const PORTABLE: Isa = Isa(Level::Portable);

    /// The best this CPU runs.
    pub fn best() -> Isa {
        Self::avx2().unwrap_or(Self::PORTABLE)
    }

    /// AVX2, when the CPU has it.
    pub fn avx2() -> Option<Isa> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            return Some(Isa(Level::Avx2));
        }
        None
    }

    /// Whether the AVX2 variants run.
    #[inline]
    pub fn has_avx2(self) -> bool {
        self.0 == Level::Avx2
    }

    pub fn name(self) -> &'static str {
        match self.0 {
            Level::Portable => "portable",
            Level::Avx2 => "avx2",
        }
    }
}

impl Default for Isa {
    fn default() -> Self {
        Self::best()
    }
}

/// `isa_variants! { fn name(isa: Isa, a: A, ...) -> R = implementation; }` defines `name`,
/// which runs `implementation(a, ...)` (an `#[inline(always)]` function) compiled for AVX2
/// when `isa` has it, else as the portable build. The one place the dispatch is written.
macro_rules! isa_variants {
    ($(#[$meta:meta])* $vis:vis fn $name:ident($isa:ident: Isa, $($arg:ident: $ty:ty),* $(,)?) -> $ret:ty = $imp:path;) => {
        $(#[$meta])*
        $vis fn $name($isa: $crate::encoding::simd::Isa, $($arg: $ty),*) -> $ret {
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2")]
            fn avx2($($arg: $ty),*) -> $ret {
                $imp($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            if $isa.has_avx2() {
                // SAFETY: an `Isa` has AVX2 only when the CPU does (`Isa::best`, `Isa::avx2`).
                return unsafe { avx2($($arg),*) };
            }
            $imp($($arg),*)
        }
    };
}
pub(crate) use isa_variants;
