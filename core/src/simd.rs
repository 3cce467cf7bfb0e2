//! A second build of a stage for AVX2, chosen at run time on an x86-64 host.
//!
//! [`with_avx2_lanes!`] defines a function whose body is compiled twice: for the target's baseline
//! (SSE2 on x86-64, the only build on every other target) and, on an x86-64 host with the
//! `std` feature, once more with `avx2` enabled, which runs when the processor has AVX2. Four
//! f64 lanes fill one AVX register (two SSE2 ones), and AVX's three-operand encoding spares
//! SSE2's register copies. Both builds perform the same IEEE operations on every value: `fma`
//! is not enabled, and Rust never contracts a multiplication and an addition by itself, so
//! the two give the same bits (the golden digests check it on every host).

/// Defines `fn $name(args) -> ret`, running `$body::<W>(args)` for a body generic over its
/// lane type `W: Wide` (module doc): the baseline build
/// runs it with [`crate::num::Lanes`] (arrays), the AVX2 build with the AVX register type
/// (`crate::num::avx::Avx4`), the same operations on the same values.
macro_rules! with_avx2_lanes {
    (
        $(#[$meta:meta])*
        $vis:vis fn $name:ident $(<$($lt:lifetime),*>)? ($($arg:ident : $ty:ty),* $(,)?) -> $ret:ty
        = $body:ident
    ) => {
        $(#[$meta])*
        $vis fn $name $(<$($lt),*>)? ($($arg: $ty),*) -> $ret {
            #[cfg(all(feature = "std", target_arch = "x86_64", not(feature = "f32")))]
            {
                #[target_feature(enable = "avx2")]
                fn avx2 $(<$($lt),*>)? ($($arg: $ty),*) -> $ret {
                    $body::<crate::num::avx::Avx4>($($arg),*)
                }
                if std::is_x86_feature_detected!("avx2") {
                    // SAFETY: calling a `#[target_feature(enable = "avx2")]` function is
                    // unsound only on a processor without AVX2; the detection above found it
                    // (`is_x86_feature_detected!` also checks that the OS saves the AVX
                    // registers).
                    #[allow(unsafe_code)]
                    return unsafe { avx2($($arg),*) };
                }
            }
            $body::<crate::num::Lanes>($($arg),*)
        }
    };
}

pub(crate) use with_avx2_lanes;
