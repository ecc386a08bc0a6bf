//! The run-time choice of the batched physics: scalar, or lanes with the widest instructions
//! the CPU has.

use crate::error::Error;

/// The instruction set the lanes are compiled for ([`crate::physics::lanes::step_lanes`]).
/// Every variant gives the same bits; they differ only in speed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Isa {
    /// The build's baseline (SSE2 on x86-64: two lanes per instruction).
    Baseline,
    /// AVX2: four `f64` lanes per instruction.
    Avx2,
    /// AVX-512F: eight `f64` lanes per instruction.
    Avx512,
}

impl Isa {
    /// Whether this CPU can run `self`.
    pub fn available(self) -> bool {
        match self {
            Isa::Baseline => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The widest available.
    pub fn widest() -> Isa {
        [Isa::Avx512, Isa::Avx2]
            .into_iter()
            .find(|i| i.available())
            .unwrap_or(Isa::Baseline)
    }

    /// The fastest available for the lanes: AVX2 where the CPU has it, else the baseline.
    /// AVX-512 is not chosen by default: its eight lanes double the working set of a group
    /// (≈ 80 kB, beyond a 48 kB L1 data cache), and on the Sapphire Rapids machine of
    /// BENCHMARKS.md `evaluate` ran 0.7× the scalar path with it against 1.3× with AVX2.
    pub fn detect() -> Isa {
        if Isa::Avx2.available() {
            Isa::Avx2
        } else {
            Isa::Baseline
        }
    }

    /// Name as in `QUADGAIT_SIMD`.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Baseline => "baseline",
            Isa::Avx2 => "avx2",
            Isa::Avx512 => "avx512",
        }
    }
}

/// How batches step their environments' physics.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    /// One environment at a time, `f64` (the fallback, and `QUADGAIT_SIMD=off`).
    Scalar,
    /// Lock-step lanes: 8 with AVX-512, 4 otherwise.
    Lanes(Isa),
}

impl Backend {
    /// `"off"` or the instruction set's name.
    pub fn name(self) -> &'static str {
        match self {
            Backend::Scalar => "off",
            Backend::Lanes(isa) => isa.name(),
        }
    }

    /// Environments per lock-step group (1 for the scalar path).
    pub fn width(self) -> usize {
        match self {
            Backend::Scalar => 1,
            Backend::Lanes(Isa::Avx512) => 8,
            Backend::Lanes(_) => 4,
        }
    }

    /// Parses a `QUADGAIT_SIMD` value: `auto` ([`Isa::detect`]), `off`, `baseline`,
    /// `avx2` or `avx512`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for another value, or an instruction set this CPU lacks.
    pub fn parse(value: &str) -> Result<Backend, Error> {
        let isa = match value {
            "auto" | "" => return Ok(Backend::Lanes(Isa::detect())),
            "off" => return Ok(Backend::Scalar),
            "baseline" => Isa::Baseline,
            "avx2" => Isa::Avx2,
            "avx512" => Isa::Avx512,
            other => {
                return Err(Error::invalid(
                    "QUADGAIT_SIMD",
                    other,
                    "one of auto, off, baseline, avx2, avx512",
                ))
            }
        };
        if !isa.available() {
            return Err(Error::invalid(
                "QUADGAIT_SIMD",
                value,
                &format!(
                    "an instruction set this CPU has (widest: {})",
                    Isa::widest().name()
                ),
            ));
        }
        Ok(Backend::Lanes(isa))
    }
}

/// The instruction set the environment variable `QUADGAIT_SIMD` asks for (default `auto`),
/// whatever the layout.
///
/// # Errors
/// As [`Backend::parse`].
pub fn simd_backend() -> Result<Backend, Error> {
    Backend::parse(std::env::var("QUADGAIT_SIMD").unwrap_or_default().trim())
}

/// Where the lanes go, as the environment variable `QUADGAIT_LAYOUT` asks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LayoutChoice {
    /// `auto` (the default): batches put environments in lanes, and an environment stepped
    /// alone puts its legs in lanes.
    Auto,
    /// `envs`: lanes across environments only (an environment alone runs scalar).
    Envs,
    /// `legs`: every environment steps alone, its legs in lanes (batches too).
    Legs,
}

/// The `QUADGAIT_LAYOUT` choice.
///
/// # Errors
/// [`Error::InvalidParameter`] for a value other than `auto`, `envs` or `legs`.
pub fn layout_choice() -> Result<LayoutChoice, Error> {
    match std::env::var("QUADGAIT_LAYOUT").unwrap_or_default().trim() {
        "auto" | "" => Ok(LayoutChoice::Auto),
        "envs" => Ok(LayoutChoice::Envs),
        "legs" => Ok(LayoutChoice::Legs),
        other => Err(Error::invalid(
            "QUADGAIT_LAYOUT",
            other,
            "one of auto, envs, legs",
        )),
    }
}

/// The backend batches use: `QUADGAIT_SIMD`'s ([`simd_backend`]), or [`Backend::Scalar`]
/// (each environment alone, in [`crate::physics::legs::layout`]) with `QUADGAIT_LAYOUT=legs`.
///
/// # Errors
/// As [`simd_backend`] and [`layout_choice`].
pub fn backend() -> Result<Backend, Error> {
    let simd = simd_backend()?;
    Ok(match layout_choice()? {
        LayoutChoice::Legs => Backend::Scalar,
        LayoutChoice::Auto | LayoutChoice::Envs => simd,
    })
}
