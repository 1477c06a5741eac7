//! The hand-written intrinsics, one module per instruction set. Everything else is portable
//! Rust that the compiler vectorises, built once per `Isa` by `simd::isa_variants!`; these
//! are the few loops it does not vectorise well (gathers of 3- and 4-byte pixels). Each has
//! a portable twin beside its caller that gives the same bits, and the callers check every
//! precondition these functions state before calling them.

#[cfg(target_arch = "x86_64")]
pub mod avx2;
#[cfg(target_arch = "x86_64")]
pub mod sse2;
