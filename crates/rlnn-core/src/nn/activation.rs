//! The hidden layer's activation: the logistic sigmoid, on an `exp` of the crate's own.

use crate::Real;

/// The logistic sigmoid `1 / (1 + e^-z)`; saturates to 0 or 1, never NaN, for finite `z`
/// (NaN in, NaN out).
///
/// Uses [`exp`] below rather than libm's `expf`: the sigmoid is half the cost of a training
/// step with libm, whose call blocks vectorisation; this one vectorises, and gives the same bits
/// on every platform.
#[inline]
pub fn sigmoid(z: Real) -> Real {
    1.0 / (1.0 + exp(-z))
}

/// `e^x` to about 1 ulp (Cephes' `expf`: Cody-Waite reduction by ln 2, degree-6 polynomial),
/// branch-free so loops over it vectorise. Arguments are clamped to [-87, 88], where `e^x` is a
/// normal f32 (so `sigmoid` saturates instead of overflowing); NaN propagates.
#[inline(always)]
fn exp(x: Real) -> Real {
    const LOG2_E: Real = std::f32::consts::LOG2_E;
    // ln 2 split so that n * LN2_HI is exact for |n| <= 2^8.
    const LN2_HI: Real = 0.693_359_4; // = 0.693359375 exactly
    const LN2_LO: Real = -2.121_944_4e-4;
    // 1.5 * 2^23: adding it rounds to the nearest integer, which lands in the low mantissa bits.
    const ROUND: Real = 12_582_912.0;
    let x = x.clamp(-87.0, 88.0);
    let shifted = x * LOG2_E + ROUND;
    let n = shifted - ROUND;
    let n_int = (shifted.to_bits() as i32).wrapping_sub(ROUND.to_bits() as i32);
    let r = x - n * LN2_HI - n * LN2_LO;
    let mut p: Real = 1.987_569_1e-4;
    p = p * r + 1.398_199_9e-3;
    p = p * r + 8.333_452e-3;
    p = p * r + 4.166_579_6e-2;
    p = p * r + 1.666_666_6e-1;
    p = p * r + 5e-1;
    let e_r = p * r * r + r + 1.0;
    e_r * Real::from_bits((n_int.wrapping_add(127) as u32) << 23)
}
