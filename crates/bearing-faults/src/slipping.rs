//! Localized defects whose passes are jittered by slip ([`Slip`]): the breakpoints and the
//! per-ball state of [`FaultModel`] when `slip.jitter_fraction` > 0.
//!
//! A race defect is met by ball j when its angle relative to the defect, p_j(t) (the
//! [`ball_angle_rad`] of the relative rate), is within the half-width of a pass centre; without
//! slip the centres are 2πk, with slip 2πk + (2π/N) δ_{j,k} (δ in units of the mean spacing of
//! impacts, which is 2π/N in p: successive impacts are successive balls). A ball defect meets a
//! race at ψ ≡ 0 (outer) and ψ ≡ π (inner): centres πk + π δ_k. The windows of one train never
//! overlap (|δ| ≤ 3 σ/√2 ≤ 0.22 of the spacing and the half-width is below half the period).

use std::f64::consts::{PI, TAU};

use bearing_kinematics::ball_angle_rad;

use crate::{FaultModel, ResolvedDefectKind, SegmentState, Slip};

/// One train of jittered windows in a phase that advances as phase0 + rate τ: window k has
/// centre period·k + spacing·δ_k and half-width `half_width`.
struct Train<'a> {
    phase0: f64,
    rate: f64,
    period: f64,
    spacing: f64,
    half_width: f64,
    slip: &'a Slip,
    stream: u64,
}

impl Train<'_> {
    fn centre(&self, k: i64) -> f64 {
        self.period * k as f64 + self.spacing * self.slip.offset(self.stream, k)
    }

    fn contains(&self, tau: f64) -> bool {
        let p = self.phase0 + self.rate * tau;
        let k = (p / self.period).round() as i64;
        (-1..=1).any(|dk| (p - self.centre(k + dk)).abs() <= self.half_width)
    }

    /// The first window edge strictly after τ (None if the phase does not advance).
    fn next_edge(&self, tau: f64) -> Option<f64> {
        if self.rate == 0.0 || !self.rate.is_finite() {
            return None;
        }
        let p = self.phase0 + self.rate * tau;
        let k = (p / self.period).floor() as i64;
        let mut best: Option<f64> = None;
        for dk in -2..=3 {
            let c = self.centre(k + dk);
            for e in [c - self.half_width, c + self.half_width] {
                let s = (e - self.phase0) / self.rate;
                if s > tau && best.is_none_or(|b| s < b) {
                    best = Some(s);
                }
            }
        }
        best
    }
}

impl FaultModel {
    /// The train of defect `i`, ball slot `j` (race defects) or of the ball (ball defects).
    fn train(&self, i: usize, j: usize) -> Train<'_> {
        let d = &self.defects[i];
        let stream = ((i as u64) << 32) | j as u64;
        match d.kind {
            ResolvedDefectKind::Race { rel0, rel_rate } => Train {
                phase0: ball_angle_rad(j + 1, self.n_balls, rel_rate, 0.0, rel0),
                rate: rel_rate,
                period: TAU,
                spacing: TAU / self.n_balls as f64,
                half_width: d.half_width,
                slip: &self.slip,
                stream,
            },
            ResolvedDefectKind::Ball { psi0, spin, .. } => Train {
                phase0: psi0,
                rate: spin,
                period: PI,
                spacing: PI,
                half_width: d.half_width,
                slip: &self.slip,
                stream,
            },
        }
    }

    /// The ball slots a defect's trains belong to: every ball for a race defect, the ball itself
    /// for a ball defect.
    fn train_slots(&self, i: usize) -> std::ops::Range<usize> {
        match self.defects[i].kind {
            ResolvedDefectKind::Race { .. } => 0..self.n_balls,
            ResolvedDefectKind::Ball { ball, .. } => ball..ball + 1,
        }
    }

    /// [`FaultModel::next_breakpoint`] with slip.
    pub(crate) fn next_breakpoint_slipping(&self, t: f64) -> Option<f64> {
        let mut best = self.next_pulse_edge(t);
        for i in 0..self.defects.len() {
            for j in self.train_slots(i) {
                if let Some(s) = self.train(i, j).next_edge(t) {
                    best = best.min(s);
                }
            }
        }
        best.is_finite().then_some(best)
    }

    /// [`FaultModel::state_at`] with slip.
    pub(crate) fn state_at_slipping(&self, t: f64, state: &mut SegmentState) {
        self.pulse_state_at(t, state);
        for i in 0..self.defects.len() {
            let depth = self.defects[i].depth_m;
            for j in self.train_slots(i) {
                if self.train(i, j).contains(t) {
                    let v = &mut state.extra_clearance_m[j];
                    *v = v.max(depth);
                }
            }
        }
    }
}
