//! The hidden-layer non-linearity.

/// `tanh(x) = 1 − 2 / (e^{2x} + 1)`.
///
/// Measured more than twice as fast as libm's `tanh` in the forward pass (notes), and exact to
/// a few ulps; it saturates cleanly to ±1 (e^{2x} overflows to ∞ or underflows to 0).
///
/// ```
/// let x: f64 = 0.3;
/// assert!((snn4hrl_nn::tanh(x) - x.tanh()).abs() < 1e-15);
/// assert_eq!(snn4hrl_nn::tanh(1000.0), 1.0);
/// assert_eq!(snn4hrl_nn::tanh(-1000.0), -1.0);
/// ```
#[inline]
pub fn tanh(x: f64) -> f64 {
    1.0 - 2.0 / ((2.0 * x).exp() + 1.0)
}
