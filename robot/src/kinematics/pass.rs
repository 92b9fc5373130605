//! One integration pass of the torsionally compliant model (paper eq. 1-2, conventions.md),
//! generic over the scalar type so the same code yields values (`f64`) and exact derivatives of
//! the discrete map (`Dual<D>`).
//!
//! The arclength `[0, l_1]` is cut at the break points (tube ends `l_i`, starts of curved parts
//! `l_i − L_c,i`) into segments with constant coefficients. On each segment the torsion
//! `psi'' = g(psi)` is integrated with the 4th-order, 3-stage Runge–Kutta–Nyström method
//! (first stage shared with the previous step), and the backbone `R' = R û`, `xi' = R e3` with
//! a 4th-order Magnus step on SE(3) (Simpson nodes, midpoint from the cubic Hermite interpolant
//! of psi), which is exact wherever the curvature is constant.

use crate::lie::{M3, V3, cross, mat_mul, mat_vec, rot_z, se3_exp};
use crate::scalar::Scalar;

/// Most tube pairs a segment can couple (6 tubes).
const MAX_PAIRS: usize = 15;
/// Most break points, start and end included (6 tubes).
const MAX_POINTS: usize = 14;

/// Constants of one tube used by the integrator.
#[derive(Clone, Copy, Debug)]
pub(crate) struct TubeConst {
    /// Bending stiffness `E I` (N mm²).
    pub kb: f64,
    /// Torsional stiffness `G J` (N mm²).
    pub kt: f64,
    /// Precurvature of the curved part (1/mm).
    pub kappa: f64,
    /// Length of the curved part (mm).
    pub curved_mm: f64,
    /// Total length (mm).
    pub length_mm: f64,
}

/// The integrator's inputs: joint values and the unknown torsion rates at the base.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PassInput<T, const N: usize> {
    /// Deployed lengths `l_i` (mm).
    pub l: [T; N],
    /// Base rotations `a_i` (rad).
    pub a: [T; N],
    /// `psi_i'(0)` (rad/mm).
    pub v: [T; N],
}

/// The state of the backbone at one arclength.
#[derive(Clone, Copy, Debug)]
pub(crate) struct NodeT<T, const N: usize> {
    /// Arclength (mm).
    pub s: T,
    /// Orientation of tube 1's material frame in the base frame.
    pub r: M3<T>,
    /// Position (mm).
    pub p: V3<T>,
    /// Tube rotations `psi_i` (rad).
    pub psi: [T; N],
    /// Torsion rates `psi_i'` (rad/mm).
    pub dpsi: [T; N],
}

/// What a pass produced.
pub(crate) struct PassOutput<T, const N: usize> {
    /// `psi_i'(l_i)`, the shooting residual (rad/mm).
    pub residual: [T; N],
    /// Every integration node, base first (full passes only).
    pub nodes: Vec<NodeT<T, N>>,
    /// The node index at which each tube ends.
    pub tube_end_node: [usize; N],
    /// Backbone states at the requested arclengths, in request order (full passes only).
    pub samples: Vec<NodeT<T, N>>,
}

/// A segment's constant coefficients.
struct Segment<const N: usize> {
    present: [bool; N],
    /// Active torsion couplings `(i, j, c_ij, c_ji)`: `psi_i'' += c_ij sin(psi_i − psi_j)`,
    /// `psi_j'' −= c_ji sin(psi_i − psi_j)`.
    pairs: [(usize, usize, f64, f64); MAX_PAIRS],
    npairs: usize,
    /// Bending weights `k_jb kappa_j / k_b` of the present, curved tubes.
    w: [f64; N],
    /// Number of present, curved tubes.
    ncurved: usize,
}

impl<const N: usize> Segment<N> {
    fn new(tubes: &[TubeConst; N], present: [bool; N], curved: [bool; N]) -> Self {
        let kb_total: f64 = (0..N).filter(|&i| present[i]).map(|i| tubes[i].kb).sum();
        let mut seg = Segment {
            present,
            pairs: [(0, 0, 0.0, 0.0); MAX_PAIRS],
            npairs: 0,
            w: [0.0; N],
            ncurved: 0,
        };
        if kb_total <= 0.0 {
            return seg;
        }
        let active = |i: usize| present[i] && curved[i] && tubes[i].kappa != 0.0;
        for i in 0..N {
            if active(i) {
                seg.w[i] = tubes[i].kb * tubes[i].kappa / kb_total;
                seg.ncurved += 1;
                for j in i + 1..N {
                    if active(j) {
                        let kk =
                            tubes[i].kb * tubes[j].kb * tubes[i].kappa * tubes[j].kappa / kb_total;
                        seg.pairs[seg.npairs] = (i, j, kk / tubes[i].kt, kk / tubes[j].kt);
                        seg.npairs += 1;
                    }
                }
            }
        }
        seg
    }

    /// `psi''` as a function of `psi`.
    #[inline(always)]
    fn accel<T: Scalar>(&self, psi: &[T; N]) -> [T; N] {
        let mut out = [T::cst(0.0); N];
        for &(i, j, cij, cji) in &self.pairs[..self.npairs] {
            let (s, _) = (psi[i] - psi[j]).sin_cos();
            out[i] += s * cij;
            out[j] -= s * cji;
        }
        out
    }

    /// Bending and torsion curvature `u` in tube 1's frame.
    #[inline(always)]
    fn curvature<T: Scalar>(&self, psi: &[T; N], dpsi: &[T; N]) -> V3<T> {
        let mut ux = T::cst(self.w[0]);
        let mut uy = T::cst(0.0);
        for j in 1..N {
            if self.w[j] != 0.0 {
                let (s, c) = (psi[j] - psi[0]).sin_cos();
                ux += c * self.w[j];
                uy += s * self.w[j];
            }
        }
        [ux, uy, dpsi[0]]
    }

    /// The curvature is constant along the segment: no coupled torsion and at most one
    /// curved tube (then `psi` is linear and `u` fixed).
    fn constant_curvature(&self) -> bool {
        self.npairs == 0 && (self.ncurved == 0 || (self.ncurved == 1 && self.w[0] != 0.0))
    }
}

/// Cubic Hermite interpolation on `[0, 1]` of a value with end values `y0`, `y1` and end
/// derivatives (already scaled by the step) `m0`, `m1`, at fraction `t`.
#[inline(always)]
fn hermite<T: Scalar>(y0: T, m0: T, y1: T, m1: T, t: T) -> T {
    let t2 = t * t;
    let t3 = t2 * t;
    let h00 = t3 * 2.0 - t2 * 3.0 + 1.0;
    let h10 = t3 - t2 * 2.0 + t;
    let h01 = t2 * 3.0 - t3 * 2.0;
    let h11 = t3 - t2;
    h00 * y0 + h10 * m0 + h01 * y1 + h11 * m1
}

/// The 4th-order Magnus step on SE(3) from curvatures at the start, middle and end of a step
/// of length `h`: returns the relative rotation and translation.
#[inline(always)]
fn magnus_step<T: Scalar>(u0: V3<T>, um: V3<T>, u1: V3<T>, h: T) -> (M3<T>, V3<T>) {
    let h6 = h * (1.0 / 6.0);
    let h2_12 = h * h * (1.0 / 12.0);
    let c = cross(u0, u1);
    let w = [
        h6 * (u0[0] + um[0] * 4.0 + u1[0]) + h2_12 * c[0],
        h6 * (u0[1] + um[1] * 4.0 + u1[1]) + h2_12 * c[1],
        h6 * (u0[2] + um[2] * 4.0 + u1[2]) + h2_12 * c[2],
    ];
    // Linear part: h e3 + h²/12 ((u0 − u1) × e3).
    let d = [u0[0] - u1[0], u0[1] - u1[1]];
    let v = [h2_12 * d[1], -(h2_12 * d[0]), h];
    se3_exp(w, v)
}

/// Break points of `[0, l_1]` and the segment coefficients between them.
struct Grid<T, const N: usize> {
    points: [T; MAX_POINTS],
    npoints: usize,
    /// Index (into `points`) of each tube's end.
    end_idx: [usize; N],
    segments: Vec<Segment<N>>,
}

impl<T: Scalar, const N: usize> Grid<T, N> {
    fn new(tubes: &[TubeConst; N], l: &[T; N]) -> Self {
        let l1 = l[0].re();
        // (value, tube, is_end)
        let mut cand: [(T, usize, bool); MAX_POINTS] = [(T::cst(0.0), 0, false); MAX_POINTS];
        let mut nc = 0;
        // A tube end or curve start exactly at s = 0 is kept as a (zero-length) break point, so
        // derivatives there are the one-sided ones of extending the tube: a fully retracted
        // tube (l_i = 0, where a DLS iteration may land) still has a Jacobian column.
        for i in 0..N {
            let li = l[i].re();
            if i > 0 && li >= 0.0 && li < l1 {
                cand[nc] = (l[i], i, true);
                nc += 1;
            }
            let c = l[i] - tubes[i].curved_mm;
            if c.re() >= 0.0 && c.re() < li && c.re() < l1 {
                cand[nc] = (c, i, false);
                nc += 1;
            }
        }
        cand[..nc].sort_by(|a, b| a.0.re().total_cmp(&b.0.re()));
        let mut points = [T::cst(0.0); MAX_POINTS];
        let mut end_idx = [0usize; N];
        // A tube's curved part starts at segment `curve_idx`: 0 if it starts at or before the
        // insertion point, never (`usize::MAX`) if the tube has none.
        let mut curve_idx = [0usize; N];
        for i in 0..N {
            if tubes[i].curved_mm <= 0.0 || (l[i] - tubes[i].curved_mm).re() >= l1 {
                curve_idx[i] = usize::MAX;
            }
        }
        for (k, &(val, i, is_end)) in cand[..nc].iter().enumerate() {
            points[k + 1] = val;
            if is_end {
                end_idx[i] = k + 1;
            } else {
                curve_idx[i] = k + 1;
            }
        }
        let npoints = nc + 2;
        points[nc + 1] = l[0];
        for i in 0..N {
            let li = l[i].re();
            if i == 0 || li >= l1 {
                end_idx[i] = nc + 1;
            } else if li < 0.0 {
                end_idx[i] = 0;
            }
        }
        let segments = (0..npoints - 1)
            .map(|k| {
                let mut present = [false; N];
                let mut curved = [false; N];
                for i in 0..N {
                    present[i] = k < end_idx[i];
                    curved[i] = k >= curve_idx[i];
                }
                Segment::new(tubes, present, curved)
            })
            .collect();
        Grid {
            points,
            npoints,
            end_idx,
            segments,
        }
    }
}

/// Run one pass. With `FULL = false` only the torsion is integrated (for the shooting Newton
/// iterations); with `FULL = true` the backbone too, every node is recorded and the requested
/// samples (arclengths sorted ascending, with their output slots) are evaluated.
///
/// Steps: the break-point grid, the initial tube rotations, then per segment and step a
/// torsion step ([`Segment::torsion_step`]) and, for a full pass, the backbone samples inside
/// the step and the backbone step itself ([`BackboneWalk`]).
pub(crate) fn run_pass<T: Scalar, const N: usize, const FULL: bool>(
    tubes: &[TubeConst; N],
    input: &PassInput<T, N>,
    h_max_mm: f64,
    samples: &[(f64, usize)],
) -> PassOutput<T, N> {
    let grid = Grid::new(tubes, &input.l);
    let mut psi = initial_rotations(tubes, input);
    let mut dpsi = input.v;
    let mut walk = BackboneWalk::<T, N>::start::<FULL>(&psi, &dpsi, samples.len());
    let last_seg = grid.npoints - 2;
    for (k, seg) in grid.segments.iter().enumerate() {
        let s0 = grid.points[k];
        let len = grid.points[k + 1] - s0;
        let nsteps = seg.steps(len.re(), h_max_mm);
        let h = len * (1.0 / nsteps as f64);
        let mut acc0 = seg.accel(&psi);
        if FULL {
            walk.u0 = seg.curvature(&psi, &dpsi);
        }
        for step in 0..nsteps {
            let (psi1, dpsi1, acc1) = seg.torsion_step(h, &psi, &dpsi, &acc0);
            if FULL {
                let st = Step {
                    sa: s0 + h * step as f64,
                    h,
                    psi: &psi,
                    dpsi: &dpsi,
                    acc0: &acc0,
                    psi1: &psi1,
                    dpsi1: &dpsi1,
                    acc1: &acc1,
                };
                let is_last = k == last_seg && step + 1 == nsteps;
                walk.samples_in_step(seg, &st, samples, is_last);
                walk.step(seg, &st);
            }
            psi = psi1;
            dpsi = dpsi1;
            acc0 = acc1;
        }
        if FULL {
            walk.mark_tube_ends(&grid.end_idx, k + 1);
        }
    }
    PassOutput {
        residual: dpsi,
        nodes: walk.nodes,
        tube_end_node: walk.tube_end_node,
        samples: walk.samples,
    }
}

/// The tube rotations at the base, `psi_i(0) = a_i − beta_i psi_i'(0)`, `beta_i = l_i − L_i`.
#[inline(always)]
fn initial_rotations<T: Scalar, const N: usize>(
    tubes: &[TubeConst; N],
    input: &PassInput<T, N>,
) -> [T; N] {
    let mut psi = [T::cst(0.0); N];
    for i in 0..N {
        psi[i] = input.a[i] - (input.l[i] - tubes[i].length_mm) * input.v[i];
    }
    psi
}

impl<const N: usize> Segment<N> {
    /// The number of steps on a segment of length `len_mm`: one where the curvature is
    /// constant (the Magnus step is exact there), else steps of at most `h_max_mm`.
    #[inline(always)]
    fn steps(&self, len_mm: f64, h_max_mm: f64) -> usize {
        if self.constant_curvature() {
            1
        } else {
            ((len_mm / h_max_mm).ceil() as usize).max(1)
        }
    }

    /// One torsion step of length `h` from `(psi, dpsi)` with `acc0 = psi''` there:
    /// Runge–Kutta–Nyström, 4th order, nodes 0, 1/2, 1 (exact, linear `psi`, without
    /// couplings). Returns `psi`, `psi'` and `psi''` at the step's end.
    #[inline(always)]
    fn torsion_step<T: Scalar>(
        &self,
        h: T,
        psi: &[T; N],
        dpsi: &[T; N],
        acc0: &[T; N],
    ) -> ([T; N], [T; N], [T; N]) {
        if self.npairs == 0 {
            let mut psi1 = *psi;
            for i in 0..N {
                if self.present[i] {
                    psi1[i] += h * dpsi[i];
                }
            }
            return (psi1, *dpsi, [T::cst(0.0); N]);
        }
        let mut y2 = *psi;
        for i in 0..N {
            if self.present[i] {
                y2[i] += h * dpsi[i] * 0.5 + h * h * acc0[i] * 0.125;
            }
        }
        let k2 = self.accel(&y2);
        let mut y3 = *psi;
        for i in 0..N {
            if self.present[i] {
                y3[i] += h * dpsi[i] + h * h * k2[i] * 0.5;
            }
        }
        let k3 = self.accel(&y3);
        let mut psi1 = *psi;
        let mut dpsi1 = *dpsi;
        for i in 0..N {
            if self.present[i] {
                psi1[i] += h * dpsi[i] + h * h * (acc0[i] + k2[i] * 2.0) * (1.0 / 6.0);
                dpsi1[i] += h * (acc0[i] + k2[i] * 4.0 + k3[i]) * (1.0 / 6.0);
            }
        }
        let acc1 = self.accel(&psi1);
        (psi1, dpsi1, acc1)
    }
}

/// One torsion step: from arclength `sa` over `h`, the torsion at its start (`psi`, `dpsi`,
/// `acc0`) and end (`psi1`, `dpsi1`, `acc1`).
struct Step<'a, T, const N: usize> {
    sa: T,
    h: T,
    psi: &'a [T; N],
    dpsi: &'a [T; N],
    acc0: &'a [T; N],
    psi1: &'a [T; N],
    dpsi1: &'a [T; N],
    acc1: &'a [T; N],
}

impl<T: Scalar, const N: usize> Step<'_, T, N> {
    /// `psi` and `psi'` at fraction `t` of the step (cubic Hermite interpolation).
    #[inline(always)]
    fn interp(&self, t: T) -> ([T; N], [T; N]) {
        let h = self.h;
        let mut ps = [T::cst(0.0); N];
        let mut dps = [T::cst(0.0); N];
        for i in 0..N {
            ps[i] = hermite(
                self.psi[i],
                h * self.dpsi[i],
                self.psi1[i],
                h * self.dpsi1[i],
                t,
            );
            dps[i] = hermite(
                self.dpsi[i],
                h * self.acc0[i],
                self.dpsi1[i],
                h * self.acc1[i],
                t,
            );
        }
        (ps, dps)
    }
}

/// The backbone of a full pass as it is integrated: the current frame (`r`, `p`) and
/// curvature `u0`, the nodes so far, the requested samples and where each tube ended.
struct BackboneWalk<T, const N: usize> {
    r: M3<T>,
    p: V3<T>,
    u0: V3<T>,
    nodes: Vec<NodeT<T, N>>,
    samples: Vec<NodeT<T, N>>,
    next_sample: usize,
    tube_end_node: [usize; N],
}

impl<T: Scalar, const N: usize> BackboneWalk<T, N> {
    /// At the base with the tube rotations `psi` and rates `dpsi`: for a full pass, the base
    /// node and `sample_count` sample slots; otherwise nothing is recorded.
    #[inline(always)]
    fn start<const FULL: bool>(psi: &[T; N], dpsi: &[T; N], sample_count: usize) -> Self {
        let r = rot_z(psi[0]);
        let p = [T::cst(0.0); 3];
        let mut walk = Self {
            r,
            p,
            u0: [T::cst(0.0); 3],
            nodes: Vec::new(),
            samples: Vec::new(),
            next_sample: 0,
            tube_end_node: [0usize; N],
        };
        if FULL {
            let base = NodeT {
                s: T::cst(0.0),
                r,
                p,
                psi: *psi,
                dpsi: *dpsi,
            };
            walk.nodes.reserve(32);
            walk.samples.resize(sample_count, base);
            walk.nodes.push(base);
        }
        walk
    }

    /// Evaluates the requested samples that fall inside `st` (all remaining ones on the last
    /// step), by a partial Magnus step from the step's start.
    #[inline(always)]
    fn samples_in_step(
        &mut self,
        seg: &Segment<N>,
        st: &Step<'_, T, N>,
        samples: &[(f64, usize)],
        is_last: bool,
    ) {
        let sb = st.sa + st.h;
        while self.next_sample < samples.len() && (samples[self.next_sample].0 < sb.re() || is_last)
        {
            let (s_req, slot) = samples[self.next_sample];
            let delta = T::cst(s_req) - st.sa;
            // A zero-length step (coinciding break points, or l_1 = 0) has no interior.
            let t = if st.h.re() > 0.0 {
                delta / st.h
            } else {
                T::cst(0.0)
            };
            let (psm, dpsm) = st.interp(t * 0.5);
            let (pse, dpse) = st.interp(t);
            let (dr, dp) = magnus_step(
                self.u0,
                seg.curvature(&psm, &dpsm),
                seg.curvature(&pse, &dpse),
                delta,
            );
            let rp = mat_vec(&self.r, dp);
            self.samples[slot] = NodeT {
                s: T::cst(s_req),
                r: mat_mul(&self.r, &dr),
                p: [self.p[0] + rp[0], self.p[1] + rp[1], self.p[2] + rp[2]],
                psi: pse,
                dpsi: dpse,
            };
            self.next_sample += 1;
        }
    }

    /// The backbone over the whole step (Magnus step), recorded as a node.
    #[inline(always)]
    fn step(&mut self, seg: &Segment<N>, st: &Step<'_, T, N>) {
        let u1 = seg.curvature(st.psi1, st.dpsi1);
        let um = if seg.constant_curvature() {
            self.u0
        } else {
            let (psm, dpsm) = st.interp(T::cst(0.5));
            seg.curvature(&psm, &dpsm)
        };
        let (dr, dp) = magnus_step(self.u0, um, u1, st.h);
        let rp = mat_vec(&self.r, dp);
        self.p = [self.p[0] + rp[0], self.p[1] + rp[1], self.p[2] + rp[2]];
        self.r = mat_mul(&self.r, &dr);
        self.u0 = u1;
        self.nodes.push(NodeT {
            s: st.sa + st.h,
            r: self.r,
            p: self.p,
            psi: *st.psi1,
            dpsi: *st.dpsi1,
        });
    }

    /// The last node is where each tube ending at break point `point` ends.
    #[inline(always)]
    fn mark_tube_ends(&mut self, end_idx: &[usize; N], point: usize) {
        for i in 0..N {
            if end_idx[i] == point {
                self.tube_end_node[i] = self.nodes.len() - 1;
            }
        }
    }
}
