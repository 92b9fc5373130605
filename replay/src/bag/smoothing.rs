//! The desired shape of Section V-B: the commanded tip positions smoothed by a causal Gaussian
//! kernel estimator (Nadaraya–Watson) that predicts x and y from z, one point appended per
//! waypoint; or the raw commands.
//!
//! For the k-th command `p_k = (x_k, y_k, z_k)` the smoothed point is
//! `(x̂(z_k), ŷ(z_k), z_k)` with
//! `x̂(z) = Σ_{j≤k} K((z − z_j)/λ) x_j / Σ_{j≤k} K((z − z_j)/λ)`, `K(u) = exp(−u²/2)`,
//! over the commands so far only (causal). Commands farther than [`CUTOFF_BANDWIDTHS`] · λ in z
//! are left out (their weight is below `exp(−8) ≈ 3.4·10⁻⁴` of the nearest one's); the
//! commands are kept sorted by z, so a step costs a binary search and a sum over the window.

use nalgebra::Vector3;

use crate::error::{ReplayError, Result};

/// The paper's bandwidth λ (mm).
pub const PAPER_BANDWIDTH_MM: f64 = 5.0;

/// Commands farther than this many bandwidths in z do not enter an estimate.
pub const CUTOFF_BANDWIDTHS: f64 = 4.0;

/// How the desired shape is built from the commanded tip positions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DesiredMode {
    /// Section V-B: each command smoothed by the Gaussian kernel estimator of bandwidth
    /// `bandwidth_mm` (λ; `f64::INFINITY` gives the running mean of x and y).
    Smoothed {
        /// λ (mm).
        bandwidth_mm: f64,
    },
    /// The raw command history (the simulation study's `ξ* = [p_1*, …, p_k*]`).
    Raw,
}

impl DesiredMode {
    /// `smoothed` or `raw`.
    pub fn key(self) -> &'static str {
        match self {
            DesiredMode::Smoothed { .. } => "smoothed",
            DesiredMode::Raw => "raw",
        }
    }

    /// The bandwidth of [`DesiredMode::Smoothed`], `None` for raw.
    pub fn bandwidth_mm(self) -> Option<f64> {
        match self {
            DesiredMode::Smoothed { bandwidth_mm } => Some(bandwidth_mm),
            DesiredMode::Raw => None,
        }
    }

    /// The desired point appended at each command, in order.
    ///
    /// # Errors
    ///
    /// [`ReplayError::BadSetting`] for a bandwidth that is not positive.
    pub fn desired_points(self, commands_mm: &[Vector3<f64>]) -> Result<Vec<Vector3<f64>>> {
        match self {
            DesiredMode::Raw => Ok(commands_mm.to_vec()),
            DesiredMode::Smoothed { bandwidth_mm } => {
                let mut smoother = KernelSmoother::new(bandwidth_mm)?;
                Ok(commands_mm.iter().map(|p| smoother.push(*p)).collect())
            }
        }
    }
}

/// The causal Gaussian kernel estimator of x and y from z.
#[derive(Clone, Debug)]
pub struct KernelSmoother {
    bandwidth_mm: f64,
    /// `(z, x, y)` of every command so far, sorted by z.
    sorted: Vec<[f64; 3]>,
}

impl KernelSmoother {
    /// An estimator with bandwidth λ = `bandwidth_mm` (positive; may be infinite).
    ///
    /// # Errors
    ///
    /// [`ReplayError::BadSetting`] when λ is not positive (or NaN).
    pub fn new(bandwidth_mm: f64) -> Result<Self> {
        if bandwidth_mm.is_nan() || bandwidth_mm <= 0.0 {
            return Err(ReplayError::bad_setting(
                "bandwidth_mm",
                format!("{bandwidth_mm}: the kernel bandwidth must be positive"),
            ));
        }
        Ok(Self {
            bandwidth_mm,
            sorted: Vec::new(),
        })
    }

    /// The commands added so far.
    pub fn len(&self) -> usize {
        self.sorted.len()
    }

    /// Whether no command was added yet.
    pub fn is_empty(&self) -> bool {
        self.sorted.is_empty()
    }

    /// Adds the command `p_mm` and returns the smoothed point at its z (the command itself
    /// when a coordinate is not finite).
    pub fn push(&mut self, p_mm: Vector3<f64>) -> Vector3<f64> {
        if !(p_mm.x.is_finite() && p_mm.y.is_finite() && p_mm.z.is_finite()) {
            return p_mm;
        }
        let at = self.sorted.partition_point(|e| e[0] < p_mm.z);
        self.sorted.insert(at, [p_mm.z, p_mm.x, p_mm.y]);
        let reach = CUTOFF_BANDWIDTHS * self.bandwidth_mm;
        let lo = self.sorted.partition_point(|e| e[0] < p_mm.z - reach);
        let hi = self.sorted.partition_point(|e| e[0] <= p_mm.z + reach);
        let inv_var = 1.0 / (self.bandwidth_mm * self.bandwidth_mm);
        let (mut w_sum, mut x_sum, mut y_sum) = (0.0, 0.0, 0.0);
        for &[z, x, y] in &self.sorted[lo..hi] {
            let d = z - p_mm.z;
            let w = (-0.5 * d * d * inv_var).exp();
            w_sum += w;
            x_sum += w * x;
            y_sum += w * y;
        }
        // The command itself is in the window with weight 1, so w_sum >= 1.
        Vector3::new(x_sum / w_sum, y_sum / w_sum, p_mm.z)
    }
}
