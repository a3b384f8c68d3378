//! The scalar transcendental functions of the simulation, from the `libm` crate (two lanes at
//! once: [`crate::lanes`], libm's kernels lane-wise, the same bits): the same code, and
//! so the same bits, natively and in the browser's WebAssembly (where the standard library's
//! own come from a different implementation than the platform's C library). A sweep run in Web
//! Workers therefore equals the native sweep bit for bit. Square roots need nothing of this:
//! IEEE 754 rounds them exactly everywhere.

/// `sin x`.
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

/// `cos x`.
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// `(sin x, cos x)`.
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

/// `tanh x`.
pub fn tanh(x: f64) -> f64 {
    libm::tanh(x)
}

/// `eˣ`.
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// `atan2(y, x)`, rad.
pub fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}

/// `ln x`.
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}

/// Which of `cells` equal cells of one period `period` holds `t`: `⌊cells · frac(t / period)⌋`,
/// at most `cells − 1`. The fraction `x − ⌊x⌋` equals `x.rem_euclid(1.0)` to the bit for every
/// finite `x` (the sign of a zero aside), without `fmod`'s loop.
pub fn periodic_cell(t: f64, period: f64, cells: usize) -> usize {
    let x = t / period;
    (((x - x.floor()) * cells as f64) as usize).min(cells - 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn periodic_cells_are_those_of_the_euclidean_remainder() {
        let period = std::f64::consts::TAU / 0.7;
        for i in -5000..5000 {
            for t in [
                f64::from(i) * 0.0173,
                f64::from(i) * 1e3 + 1e-9,
                f64::from(i) * -1e-17,
            ] {
                let euclid = ((t / period).rem_euclid(1.0) * 720.0) as usize;
                assert_eq!(periodic_cell(t, period, 720), euclid.min(719), "t = {t}");
            }
        }
    }

    #[test]
    fn agree_with_the_standard_library_to_a_few_ulps() {
        // Within 4 ulps of the platform's own (musl's tanh is off by up to about 2).
        let close = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs());
        for i in -2000..2000 {
            let x = f64::from(i) * 0.0137;
            assert!(close(sin(x), x.sin()), "sin {x}");
            assert!(close(cos(x), x.cos()), "cos {x}");
            assert_eq!(sin_cos(x), (sin(x), cos(x)), "sin_cos {x}");
            assert!(close(tanh(x), x.tanh()), "tanh {x}");
            assert!(close(exp(x / 4.0), (x / 4.0).exp()), "exp {x}");
            if x > 0.0 {
                assert!(close(ln(x), x.ln()), "ln {x}");
            }
        }
    }
}
