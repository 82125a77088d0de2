//! The vector instructions the batched MLP routines run with, chosen once at run time.
//!
//! The default build targets baseline x86-64 (SSE2, two doubles per register). The batched
//! routines of [`crate::Mlp`] are compiled a second and a third time with AVX2 and AVX-512 enabled
//! and the widest one the CPU reports is used. It is the same Rust code each time: Rust never
//! fuses `a * b + c` into one multiply-add unless asked, and LLVM never reorders a
//! floating-point sum, so every element is computed by the same operations in the same order
//! and every width gives bitwise the same numbers (the tests in `mlp.rs` compare them).

/// An instruction set the batched routines are compiled for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Isa {
    /// Baseline x86-64 (or any other architecture).
    Portable,
    /// AVX2: four doubles per register.
    Avx2,
    /// AVX-512F: eight doubles per register.
    Avx512,
}

impl Isa {
    /// The widest instruction set this CPU reports.
    pub fn detected() -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                return Isa::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return Isa::Avx2;
            }
        }
        Isa::Portable
    }

    /// Every instruction set this CPU can run, narrowest first.
    pub fn available() -> Vec<Isa> {
        let top = Isa::detected();
        [Isa::Portable, Isa::Avx2, Isa::Avx512].into_iter().filter(|i| *i <= top).collect()
    }
}

/// Defines `$name`, which runs `$body` (an `#[inline(always)]` method) compiled for the given
/// [`Isa`]: the AVX variants are the same body compiled with those instructions enabled.
macro_rules! for_each_isa {
    ($(#[$meta:meta])* $vis:vis fn $name:ident => $body:ident ($($arg:ident : $ty:ty),* $(,)?)) => {
        $(#[$meta])*
        #[allow(unsafe_code)]
        $vis fn $name(&self, isa: $crate::isa::Isa, $($arg: $ty),*) {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx512f")]
                fn avx512(this: &Mlp, $($arg: $ty),*) {
                    this.$body($($arg),*)
                }
                #[target_feature(enable = "avx2")]
                fn avx2(this: &Mlp, $($arg: $ty),*) {
                    this.$body($($arg),*)
                }
                assert!(isa <= $crate::isa::Isa::detected(), "{isa:?} is not available on this CPU");
                match isa {
                    // SAFETY: the assert above: the CPU reports these instructions.
                    $crate::isa::Isa::Avx512 => return unsafe { avx512(self, $($arg),*) },
                    // SAFETY: as above.
                    $crate::isa::Isa::Avx2 => return unsafe { avx2(self, $($arg),*) },
                    $crate::isa::Isa::Portable => {}
                }
            }
            #[cfg(not(target_arch = "x86_64"))]
            let _ = isa;
            self.$body($($arg),*)
        }
    };
}

pub(crate) use for_each_isa;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_detected_set_is_the_widest_available() {
        let all = Isa::available();
        assert_eq!(all.first(), Some(&Isa::Portable));
        assert_eq!(all.last(), Some(&Isa::detected()));
    }
}
