//! Two lanes of `f64`: the X and Y subsystems (or two RBF nodes) computed together.
//!
//! The two axes of eq. 17 are the same equations on different states, so the plant, the
//! observer and the controller evaluate them as the lanes of one [`F2`]. Its operations are
//! plain element-wise IEEE 754 arithmetic on `[f64; 2]`, which LLVM compiles to SSE2 natively
//! and to `simd128` in the browser (`.cargo/config.toml`) once they are inlined into their
//! caller (hence `inline(always)` on the kernels); no fused multiply-add is ever formed, so
//! each lane rounds exactly as the scalar expression would, on every target.
//!
//! [`Lanes`] lets one formula serve a single axis (`f64`) and both (`F2`): the scalar and the
//! paired results are then the same bits by construction. Its transcendentals are libm's
//! (`crate::math`) for `f64`; for `F2` they are libm's own algorithms (FreeBSD's `k_sin`,
//! `k_cos`, `exp` and `expm1`) written lane-wise over the arguments the simulation meets most
//! (tilts within ±π/4, RBF exponents within ±700, switching terms within ±¼ ln 2), so they
//! too give libm's bits, and any other argument falls back to libm lane by lane. The tests
//! compare them bit for bit.

use std::ops::{Add, Div, Mul, Neg, Sub};

use crate::math;

/// Numbers one formula can be written over: `f64` for one axis, [`F2`] for both.
pub trait Lanes:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
{
    /// Every lane `v`.
    fn splat(v: f64) -> Self;
    /// `(sin x, cos x)`, libm's bits.
    fn sin_cos(self) -> (Self, Self);
}

impl Lanes for f64 {
    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }

    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        math::sin_cos(self)
    }
}

/// Two `f64` lanes, `[X, Y]` when they are the two subsystems.
#[derive(Clone, Copy, Default, PartialEq)]
#[repr(C, align(16))]
pub struct F2([f64; 2]);

impl std::fmt::Debug for F2 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.lanes().fmt(f)
    }
}

impl F2 {
    /// `[a, b]`.
    #[inline(always)]
    pub const fn new(a: f64, b: f64) -> Self {
        Self([a, b])
    }

    /// Both lanes, X first.
    #[inline(always)]
    pub const fn lanes(self) -> [f64; 2] {
        self.0
    }

    /// Lane `i` (0: X, 1: Y).
    #[inline(always)]
    pub const fn lane(self, i: usize) -> f64 {
        self.0[i]
    }

    /// The lane-wise `f`.
    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Self(self.0.map(f))
    }

    /// `tanh x` lane-wise, libm's bits.
    #[inline(always)]
    pub fn tanh(self) -> Self {
        // 2⁻⁵⁵ ≤ |x| ≤ ¼ ln 2: libm's tanh is −t / (t + 2) with t = expm1(−2|x|) there, and
        // its expm1 needs no reduction (k = 0).
        let fast = |x: f64| (0x3c80_0000..=0x3fc6_2e42).contains(&abs_high_word(x));
        if !self.lanes().iter().all(|&x| fast(x)) {
            return self.map(math::tanh);
        }
        // expm1(x) for x = −2|x| (FreeBSD's s_expm1.c, k = 0)
        let x = self.map(f64::abs) * -2.0;
        let hfx = x * 0.5;
        let hxs = x * hfx;
        let r1 = hxs
            * (hxs * (hxs * (hxs * (hxs * EXPM1_Q5 + EXPM1_Q4) + EXPM1_Q3) + EXPM1_Q2) + EXPM1_Q1)
            + 1.0;
        let t = Self::splat(3.0) - r1 * hfx;
        let e = hxs * ((r1 - t) / (Self::splat(6.0) - x * t));
        let t = x - (x * e - hxs);
        let tanh = -t / (t + 2.0);
        let [x0, x1] = self.lanes();
        Self::new(tanh.lane(0).copysign(x0), tanh.lane(1).copysign(x1))
    }

    /// `eˣ` lane-wise, libm's bits.
    #[inline(always)]
    pub fn exp(self) -> Self {
        // |x| within (2⁻²⁸, 700): libm's reduction and polynomial, with a normal result.
        let fast = |x: f64| (0x3e30_0001..0x4085_e000).contains(&abs_high_word(x));
        if !self.lanes().iter().all(|&x| fast(x)) {
            return self.map(math::exp);
        }
        // libm's k, branch for branch: a node's lane stays in one range from step to step.
        let k = self.lanes().map(|x| {
            let hx = abs_high_word(x);
            if hx <= 0x3fd6_2e42 {
                0
            } else if hx < 0x3ff0_a2b2 {
                if x < 0.0 { -1 } else { 1 }
            } else {
                (EXP_INVLN2 * x + 0.5f64.copysign(x)) as i32
            }
        });
        // With k = 0 these are exactly libm's `hi = x, lo = 0`.
        let kf = Self::new(f64::from(k[0]), f64::from(k[1]));
        let hi = self - kf * EXP_LN2HI;
        let lo = kf * EXP_LN2LO;
        let x = hi - lo;
        let xx = x * x;
        let c = x - xx * ((((xx * EXP_P5 + EXP_P4) * xx + EXP_P3) * xx + EXP_P2) * xx + EXP_P1);
        let y = (x * c / (Self::splat(2.0) - c) - lo + hi) + 1.0;
        // scalbn(y, k) for |k| ≤ 1010: one exact multiplication by 2ᵏ (by 1 when k = 0).
        let [p0, p1] = k.map(|k| f64::from_bits(((0x3ff + k) as u64) << 52));
        y * Self::new(p0, p1)
    }
}

/// The high 32 bits of `|x|`, as libm's range tests read them.
#[inline(always)]
fn abs_high_word(x: f64) -> u32 {
    ((x.to_bits() >> 32) as u32) & 0x7fff_ffff
}

impl Lanes for F2 {
    #[inline(always)]
    fn splat(v: f64) -> Self {
        Self([v, v])
    }

    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        // 2⁻²⁷√2 ≤ |x| ≤ π/4: libm takes its kernels at x with no reduction.
        let fast = |x: f64| (0x3e46_a09e..=0x3fe9_21fb).contains(&abs_high_word(x));
        if !self.lanes().iter().all(|&x| fast(x)) {
            let [(s0, c0), (s1, c1)] = self.lanes().map(math::sin_cos);
            return (Self::new(s0, s1), Self::new(c0, c1));
        }
        let x = self;
        let z = x * x;
        let w = z * z;
        // k_sin(x, 0, 0)
        let r = (z * (z * SIN_S4 + SIN_S3) + SIN_S2) + z * w * (z * SIN_S6 + SIN_S5);
        let sin = x + z * x * (z * r + SIN_S1);
        // k_cos(x, 0)
        let r =
            z * (z * (z * COS_C3 + COS_C2) + COS_C1) + w * w * (z * (z * COS_C6 + COS_C5) + COS_C4);
        let hz = z * 0.5;
        let w = Self::splat(1.0) - hz;
        let cos = w + (((Self::splat(1.0) - w) - hz) + (z * r - x * 0.0));
        (sin, cos)
    }
}

macro_rules! lane_op {
    ($trait:ident, $method:ident) => {
        impl $trait for F2 {
            type Output = F2;
            #[inline(always)]
            fn $method(self, rhs: F2) -> F2 {
                F2([self.0[0].$method(rhs.0[0]), self.0[1].$method(rhs.0[1])])
            }
        }
        impl $trait<f64> for F2 {
            type Output = F2;
            #[inline(always)]
            fn $method(self, rhs: f64) -> F2 {
                F2([self.0[0].$method(rhs), self.0[1].$method(rhs)])
            }
        }
    };
}

lane_op!(Add, add);
lane_op!(Sub, sub);
lane_op!(Mul, mul);
lane_op!(Div, div);

impl Neg for F2 {
    type Output = F2;
    #[inline(always)]
    fn neg(self) -> F2 {
        F2([-self.0[0], -self.0[1]])
    }
}

// FreeBSD's k_sin.c and k_cos.c, as libm has them (by their bits, as printed there).
const SIN_S1: f64 = f64::from_bits(0xBFC5_5555_5555_5549); // -1.66666666666666324348e-01
const SIN_S2: f64 = f64::from_bits(0x3F81_1111_1110_F8A6); // 8.33333333332248946124e-03
const SIN_S3: f64 = f64::from_bits(0xBF2A_01A0_19C1_61D5); // -1.98412698298579493134e-04
const SIN_S4: f64 = f64::from_bits(0x3EC7_1DE3_57B1_FE7D); // 2.75573137070700676789e-06
const SIN_S5: f64 = f64::from_bits(0xBE5A_E5E6_8A2B_9CEB); // -2.50507602534068634195e-08
const SIN_S6: f64 = f64::from_bits(0x3DE5_D93A_5ACF_D57C); // 1.58969099521155010221e-10
const COS_C1: f64 = f64::from_bits(0x3FA5_5555_5555_554C); // 4.16666666666666019037e-02
const COS_C2: f64 = f64::from_bits(0xBF56_C16C_16C1_5177); // -1.38888888888741095749e-03
const COS_C3: f64 = f64::from_bits(0x3EFA_01A0_19CB_1590); // 2.48015872894767294178e-05
const COS_C4: f64 = f64::from_bits(0xBE92_7E4F_809C_52AD); // -2.75573143513906633035e-07
const COS_C5: f64 = f64::from_bits(0x3E21_EE9E_BDB4_B1C4); // 2.08757232129817482790e-09
const COS_C6: f64 = f64::from_bits(0xBDA8_FAE9_BE88_38D4); // -1.13596475577881948265e-11
// FreeBSD's s_expm1.c.
const EXPM1_Q1: f64 = f64::from_bits(0xBFA1_1111_1111_10F4); // -3.33333333333331316428e-02
const EXPM1_Q2: f64 = f64::from_bits(0x3F5A_01A0_19FE_5585); // 1.58730158725481460165e-03
const EXPM1_Q3: f64 = f64::from_bits(0xBF14_CE19_9EAA_DBB7); // -7.93650757867487942473e-05
const EXPM1_Q4: f64 = f64::from_bits(0x3ED0_CFCA_86E6_5239); // 4.00821782732936239552e-06
const EXPM1_Q5: f64 = f64::from_bits(0xBE8A_FDB7_6E09_C32D); // -2.01099218183624371326e-07
// FreeBSD's e_exp.c.
const EXP_LN2HI: f64 = f64::from_bits(0x3FE6_2E42_FEE0_0000); // 6.93147180369123816490e-01
const EXP_LN2LO: f64 = f64::from_bits(0x3DEA_39EF_3579_3C76); // 1.90821492927058770002e-10
const EXP_INVLN2: f64 = f64::from_bits(0x3FF7_1547_652B_82FE); // 1.44269504088896338700e+00
const EXP_P1: f64 = f64::from_bits(0x3FC5_5555_5555_553E); // 1.66666666666666019037e-01
const EXP_P2: f64 = f64::from_bits(0xBF66_C16C_16BE_BD93); // -2.77777777770155933842e-03
const EXP_P3: f64 = f64::from_bits(0x3F11_566A_AF25_DE2C); // 6.61375632143793436117e-05
const EXP_P4: f64 = f64::from_bits(0xBEBB_BD41_C5D2_6BF1); // -1.65339022054652515390e-06
const EXP_P5: f64 = f64::from_bits(0x3E66_3769_72BE_A4D0); // 4.13813679705723846039e-08

#[cfg(test)]
mod tests {
    use super::*;

    /// Arguments around every boundary of the fast paths and well beyond them.
    fn arguments() -> Vec<f64> {
        let mut xs: Vec<f64> = (-40_000..=40_000).map(|i| f64::from(i) * 1.37e-4).collect();
        for edge in [
            f64::from_bits(0x3e46_a09e_0000_0000),
            f64::from_bits(0x3fe9_21fb_ffff_ffff),
            std::f64::consts::FRAC_PI_4,
            f64::from_bits(0x3e30_0000_0000_0000),
            f64::from_bits(0x3fd6_2e42_ffff_ffff),
            f64::from_bits(0x3ff0_a2b2_0000_0000),
            700.0,
            708.5,
        ] {
            for ulps in 0..128 {
                let v = f64::from_bits(edge.to_bits() - 64 + ulps);
                xs.extend([v, -v]);
            }
        }
        xs.extend([
            0.0,
            -0.0,
            1e-300,
            -745.2,
            1e5,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ]);
        xs
    }

    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    #[test]
    fn sin_cos_is_libms_bit_for_bit() {
        let xs = arguments();
        // Neighbours as pairs, so both the fast path and the mixed fallback are taken.
        for pair in xs.windows(2) {
            let (s, c) = F2::new(pair[0], pair[1]).sin_cos();
            for (lane, &x) in pair.iter().enumerate() {
                let (ls, lc) = libm::sincos(x);
                assert!(same(s.lane(lane), ls), "sin {x}");
                assert!(same(c.lane(lane), lc), "cos {x}");
            }
        }
    }

    #[test]
    fn tanh_is_libms_bit_for_bit() {
        let mut xs = arguments();
        for edge in [0x3c80_0000_0000_0000u64, 0x3fc6_2e42_ffff_ffff] {
            xs.extend((0..128).map(|ulps| f64::from_bits(edge - 64 + ulps)));
        }
        // The switching terms' arguments: S/ε around the boundary layer.
        xs.extend((-100_000..100_000).map(|i| f64::from(i) * 2.3e-6));
        for pair in xs.windows(2) {
            let t = F2::new(pair[0], pair[1]).tanh();
            for (lane, &x) in pair.iter().enumerate() {
                assert!(same(t.lane(lane), libm::tanh(x)), "tanh {x}");
            }
        }
    }

    #[test]
    fn exp_is_libms_bit_for_bit() {
        let xs = arguments();
        for pair in xs.windows(2) {
            let e = F2::new(pair[0], pair[1]).exp();
            for (lane, &x) in pair.iter().enumerate() {
                assert!(same(e.lane(lane), libm::exp(x)), "exp {x}");
            }
        }
        // The RBF's exponents: −‖z − μ‖²/η² over a fine grid.
        for i in 0..200_000 {
            let x = -f64::from(i) * 3.1e-4;
            assert!(
                same(F2::new(x, x * 0.5).exp().lane(0), libm::exp(x)),
                "exp {x}"
            );
        }
    }
}
