//! [`simulate`] and its streaming form [`simulate_with_sink`].

use bearing_integrators::{
    FirstOrderObserver, IntegrationError, Newmark, OutputGrid, Rk45, SecondOrderObserver,
};
use bearing_kinematics::CharacteristicFrequencies;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::equilibrium::static_equilibrium;
use crate::error::{ScenarioError, SimulationError};
use crate::model::BearingModel;
// Defined beside `Integrator` (scenario owns the choice of integrator); re-exported here,
// where it has always been public.
pub use crate::scenario::IntegratorKind;
use crate::scenario::{InitialState, Integrator, Plan, Scenario};

/// One output sample, handed to a [`SampleSink`].
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a> {
    /// Index of the sample in the record (0 = first sample after the transient).
    pub index: usize,
    /// Time since the start of the simulation, s.
    pub t_s: f64,
    /// Displacement (x, y), m.
    pub x_m: [f64; 2],
    /// Velocity, m/s.
    pub v_m_s: [f64; 2],
    /// Acceleration, m/s².
    pub a_m_s2: [f64; 2],
    /// Contact force Q_j of each ball (0-based), N, if the scenario records ball forces or the
    /// load region (else empty).
    pub ball_forces_n: &'a [f64],
    /// The model (ball angles: [`BearingModel::ball_angle_rad`]).
    pub model: &'a BearingModel,
}

/// Receives the output samples of [`simulate_with_sink`] one by one.
pub trait SampleSink {
    /// Called once per recorded sample, in time order. Should not allocate.
    fn sample(&mut self, s: &Sample<'_>);
}

impl<F: FnMut(&Sample<'_>)> SampleSink for F {
    #[inline(always)]
    fn sample(&mut self, s: &Sample<'_>) {
        self(s);
    }
}

/// Counters of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunStats {
    /// Which integrator ran.
    pub integrator: IntegratorKind,
    /// Steps: Newmark steps (grid + partial) or RK45 accepted steps.
    pub steps: usize,
    /// RK45 rejected steps (0 for Newmark).
    pub rejected_steps: usize,
    /// Newmark: Newton iterations over the run (each one force + tangent evaluation).
    pub newton_iterations: usize,
    /// Newmark: largest number of Newton iterations in one step.
    pub max_newton_iterations: usize,
    /// RK45: right-hand-side evaluations (Newmark: equal to `newton_iterations`).
    pub evaluations: usize,
    /// Breakpoints (pulse edges, defect entries/exits) landed on.
    pub breakpoints: usize,
    /// Newton iterations of the static equilibrium (0 if not used).
    pub equilibrium_iterations: usize,
    /// Residual norm of the static equilibrium, N (0 if not used).
    pub equilibrium_residual_n: f64,
    /// Number of recorded samples.
    pub samples: usize,
}

/// Summary of a streamed run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSummary {
    /// Counters.
    pub stats: RunStats,
    /// Kinematic characteristic frequencies of the scenario.
    pub frequencies: CharacteristicFrequencies,
    /// Initial displacement (x, y) at t = 0, m.
    pub initial_x_m: [f64; 2],
    /// The ball-set origin θ_0 used, rad.
    pub theta0_rad: f64,
    /// The time plan.
    pub plan: Plan,
}

/// Load region per sample: which balls touch (Q_j > 0) and where they are.
///
/// Sample-major: entry `i * n_balls + j` is ball j (0-based) at sample i.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LoadRegion {
    /// Number of balls.
    pub n_balls: usize,
    /// Q_j > 0.
    pub in_contact: Vec<bool>,
    /// Ball angle θ_j in [0, 2π), rad.
    pub angle_rad: Vec<f64>,
}

impl LoadRegion {
    /// Balls in contact at sample i as (0-based ball, angle).
    pub fn contacts(&self, i: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let r = i * self.n_balls..(i + 1) * self.n_balls;
        self.in_contact[r.clone()]
            .iter()
            .zip(&self.angle_rad[r])
            .enumerate()
            .filter(|(_, (c, _))| **c)
            .map(|(j, (_, a))| (j, *a))
    }
}

/// The recorded response of [`simulate`]: samples after the transient, at `output_rate_hz`.
#[derive(Debug, Clone, PartialEq)]
pub struct Response {
    /// Sample times since the start of the simulation, s.
    pub time_s: Vec<f64>,
    /// x (vertical, along gravity), m.
    pub x_m: Vec<f64>,
    /// y (horizontal), m.
    pub y_m: Vec<f64>,
    /// ẋ, m/s.
    pub vx_m_s: Vec<f64>,
    /// ẏ, m/s.
    pub vy_m_s: Vec<f64>,
    /// ẍ (the paper's "vertical acceleration"), m/s².
    pub ax_m_s2: Vec<f64>,
    /// ÿ, m/s².
    pub ay_m_s2: Vec<f64>,
    /// Output sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Kinematic characteristic frequencies.
    pub frequencies: CharacteristicFrequencies,
    /// Run counters.
    pub stats: RunStats,
    /// Initial displacement at t = 0, m.
    pub initial_x_m: [f64; 2],
    /// Ball-set origin θ_0 used, rad.
    pub theta0_rad: f64,
    /// Contact force of each ball per sample, `[ball][sample]`, N (if `record.ball_forces`).
    pub ball_forces_n: Option<Vec<Vec<f64>>>,
    /// Load region per sample (if `record.load_region`).
    pub load_region: Option<LoadRegion>,
}

/// Runs a scenario and returns its recorded response (all channels preallocated once).
pub fn simulate(scenario: &Scenario) -> Result<Response, SimulationError> {
    let plan = scenario.plan()?;
    let frequencies = scenario.frequencies()?;
    let n = plan.samples;
    let nb = scenario.geometry.n_balls();
    let mut r = Response {
        time_s: Vec::with_capacity(n),
        x_m: Vec::with_capacity(n),
        y_m: Vec::with_capacity(n),
        vx_m_s: Vec::with_capacity(n),
        vy_m_s: Vec::with_capacity(n),
        ax_m_s2: Vec::with_capacity(n),
        ay_m_s2: Vec::with_capacity(n),
        sample_rate_hz: scenario.output_rate_hz,
        frequencies,
        stats: empty_stats(),
        initial_x_m: [0.0; 2],
        theta0_rad: 0.0,
        ball_forces_n: scenario
            .record
            .ball_forces
            .then(|| (0..nb).map(|_| Vec::with_capacity(n)).collect()),
        load_region: scenario.record.load_region.then(|| LoadRegion {
            n_balls: nb,
            in_contact: Vec::with_capacity(n * nb),
            angle_rad: Vec::with_capacity(n * nb),
        }),
    };
    let summary = {
        let mut sink = |s: &Sample<'_>| {
            r.time_s.push(s.t_s);
            r.x_m.push(s.x_m[0]);
            r.y_m.push(s.x_m[1]);
            r.vx_m_s.push(s.v_m_s[0]);
            r.vy_m_s.push(s.v_m_s[1]);
            r.ax_m_s2.push(s.a_m_s2[0]);
            r.ay_m_s2.push(s.a_m_s2[1]);
            if let Some(bf) = r.ball_forces_n.as_mut() {
                for (ch, q) in bf.iter_mut().zip(s.ball_forces_n) {
                    ch.push(*q);
                }
            }
            if let Some(lr) = r.load_region.as_mut() {
                for (j, q) in s.ball_forces_n.iter().enumerate() {
                    lr.in_contact.push(*q > 0.0);
                    lr.angle_rad.push(s.model.ball_angle_rad(j, s.t_s));
                }
            }
        };
        simulate_planned(scenario, plan, frequencies, &mut sink, None)?
    };
    r.stats = summary.stats;
    r.initial_x_m = summary.initial_x_m;
    r.theta0_rad = summary.theta0_rad;
    Ok(r)
}

fn empty_stats() -> RunStats {
    RunStats {
        integrator: IntegratorKind::Newmark,
        steps: 0,
        rejected_steps: 0,
        newton_iterations: 0,
        max_newton_iterations: 0,
        evaluations: 0,
        breakpoints: 0,
        equilibrium_iterations: 0,
        equilibrium_residual_n: 0.0,
        samples: 0,
    }
}

/// The initial displacement of a scenario at t = 0 and the equilibrium counters.
fn initial_state(
    scenario: &Scenario,
    model: &BearingModel,
) -> Result<([f64; 2], usize, f64), SimulationError> {
    Ok(match scenario.initial_state {
        InitialState::Origin => ([0.0; 2], 0, 0.0),
        InitialState::Displaced { x_m, y_m } => ([x_m, y_m], 0, 0.0),
        InitialState::StaticEquilibrium => {
            let e = static_equilibrium(model, 0.0)?;
            (e.x_m, e.iterations, e.residual_n)
        }
    })
}

/// Observer adapter: counts output points, keeps those of the record, computes ball forces.
struct Tap<'s, K: SampleSink> {
    /// A copy of the model (the integrator holds the original mutably) whose fault state
    /// follows the samples, for the ball forces and [`Sample::model`].
    model: BearingModel,
    /// The fault state of `model` is that at `state_t`, and no breakpoint lies in
    /// (`state_t`, `state_until`).
    state_t: f64,
    state_until: f64,
    /// Whether the state has been set inside (`state_t`, `state_until`), where it is constant.
    state_inside: bool,
    sink: &'s mut K,
    next: usize,
    first: usize,
    end: usize,
    forces: Vec<f64>,
    want_forces: bool,
    recorded: usize,
    /// Set by another thread to stop the run (polled by the integrator every
    /// `STOP_POLL_STEPS` steps).
    cancel: Option<&'s AtomicBool>,
}

impl<K: SampleSink> Tap<'_, K> {
    #[inline(always)]
    fn push(&mut self, t: f64, x: [f64; 2], v: [f64; 2], a: [f64; 2]) {
        let idx = self.next;
        self.next += 1;
        if idx < self.first || idx >= self.end {
            return;
        }
        if self.want_forces {
            self.sync_state(t);
            self.model.contact_forces(t, x[0], x[1], &mut self.forces);
        }
        let s = Sample {
            index: idx - self.first,
            t_s: t,
            x_m: x,
            v_m_s: v,
            a_m_s2: a,
            ball_forces_n: &self.forces,
            model: &self.model,
        };
        self.sink.sample(&s);
        self.recorded += 1;
    }
}

impl<K: SampleSink> Tap<'_, K> {
    /// Sets the fault state of `model` to its value at `t` (closed pulse intervals), deriving
    /// it at most twice per smooth segment (at a sample on a breakpoint, and at the first
    /// sample inside the segment) instead of at every sample.
    fn sync_state(&mut self, t: f64) {
        if t > self.state_t && t < self.state_until {
            if !self.state_inside {
                self.model.set_state_at(t);
                self.state_inside = true;
            }
            return;
        }
        self.model.set_state_at(t);
        self.state_t = t;
        self.state_until = self.model.next_breakpoint_time(t).unwrap_or(f64::INFINITY);
        self.state_inside = false;
    }
}

impl<K: SampleSink> Tap<'_, K> {
    /// Whether the caller's cancellation flag is set.
    #[inline]
    fn cancelled(&self) -> bool {
        self.cancel.is_some_and(|c| c.load(Ordering::Relaxed))
    }
}

impl<K: SampleSink> SecondOrderObserver for Tap<'_, K> {
    #[inline(always)]
    fn observe(&mut self, t: f64, x: &[f64], v: &[f64], a: &[f64]) {
        self.push(t, [x[0], x[1]], [v[0], v[1]], [a[0], a[1]]);
    }

    #[inline]
    fn stop_requested(&mut self) -> bool {
        self.cancelled()
    }
}

impl<K: SampleSink> FirstOrderObserver for Tap<'_, K> {
    #[inline(always)]
    fn observe(&mut self, t: f64, y: &[f64], dydt: &[f64]) {
        self.push(t, [y[0], y[1]], [y[2], y[3]], [dydt[2], dydt[3]]);
    }

    #[inline]
    fn stop_requested(&mut self) -> bool {
        self.cancelled()
    }
}

/// Runs a scenario and streams each recorded sample to `sink` (nothing is stored, so a sweep of
/// many cases needs memory only for what the sink keeps). The step loop allocates nothing.
pub fn simulate_with_sink<K: SampleSink>(
    scenario: &Scenario,
    sink: &mut K,
) -> Result<RunSummary, SimulationError> {
    simulate_planned(
        scenario,
        scenario.plan()?,
        scenario.frequencies()?,
        sink,
        None,
    )
}

/// [`simulate_with_sink`] that stops early when `cancel` becomes true (set from another thread,
/// e.g. on Ctrl-C): the integrator polls it every
/// [`STOP_POLL_STEPS`](bearing_integrators::STOP_POLL_STEPS) steps and the run ends with
/// `SimulationError::Integration(IntegrationError::Cancelled { .. })`. Polling does not touch
/// the numerics: a run that is not cancelled gives the same bits as [`simulate_with_sink`].
pub fn simulate_with_sink_cancellable<K: SampleSink>(
    scenario: &Scenario,
    sink: &mut K,
    cancel: &AtomicBool,
) -> Result<RunSummary, SimulationError> {
    let (plan, frequencies) = (scenario.plan()?, scenario.frequencies()?);
    simulate_planned(scenario, plan, frequencies, sink, Some(cancel))
}

/// [`simulate_with_sink`] with the scenario's plan and frequencies already computed.
fn simulate_planned<K: SampleSink>(
    scenario: &Scenario,
    plan: Plan,
    frequencies: CharacteristicFrequencies,
    sink: &mut K,
    cancel: Option<&AtomicBool>,
) -> Result<RunSummary, SimulationError> {
    let mut model = scenario.model()?;
    let span = tracing::info_span!(
        "simulate",
        name = %scenario.name,
        samples = plan.samples,
        t_end_s = plan.record_end_s
    );
    let _guard = span.enter();
    let (x0, eq_it, eq_res) = initial_state(scenario, &model)?;
    tracing::debug!(x0 = x0[0], y0 = x0[1], eq_it, "initial state");
    let nb = model.n_balls();
    let want_forces = scenario.record.ball_forces || scenario.record.load_region;
    let theta0 = model.theta0_rad();
    let mut tap = Tap {
        model: model.clone(),
        state_t: f64::NAN,
        state_until: f64::NAN,
        state_inside: false,
        sink,
        next: 0,
        first: plan.first_sample,
        end: plan.first_sample + plan.samples,
        forces: if want_forces {
            vec![0.0; nb]
        } else {
            Vec::new()
        },
        want_forces,
        recorded: 0,
        cancel,
    };
    let mut stats = empty_stats();
    stats.equilibrium_iterations = eq_it;
    stats.equilibrium_residual_n = eq_res;
    run_integrator(
        &scenario.integrator,
        &plan,
        &mut model,
        &x0,
        &mut tap,
        &mut stats,
    )?;
    stats.samples = tap.recorded;
    tracing::info!(
        steps = stats.steps,
        evaluations = stats.evaluations,
        samples = stats.samples,
        "simulation finished"
    );
    Ok(RunSummary {
        stats,
        frequencies,
        initial_x_m: x0,
        theta0_rad: theta0,
        plan,
    })
}

/// Integrates the record and fills the integrator's part of `stats`: Newmark-β on the plan's
/// grid (every `stride`-th step recorded), or RK45 with its dense output on the plan's uniform
/// sample grid.
fn run_integrator<K: SampleSink>(
    integrator: &Integrator,
    plan: &Plan,
    model: &mut BearingModel,
    x0: &[f64; 2],
    tap: &mut Tap<'_, K>,
    stats: &mut RunStats,
) -> Result<(), SimulationError> {
    let settings_error =
        |e: IntegrationError| SimulationError::Scenario(ScenarioError::from_integrator(&e));
    match integrator {
        Integrator::Newmark(s) => {
            let mut settings = s.clone();
            settings.stride = plan.stride;
            let dt = settings.dt;
            let mut nm = Newmark::new(settings).map_err(settings_error)?;
            // Grid points k·stride·dt; end half a step past the last recorded one.
            let last = (plan.first_sample + plan.samples - 1) as f64;
            let t_end = last * plan.stride as f64 * dt + 0.5 * dt;
            let st = nm.integrate(model, 0.0, x0, &[0.0, 0.0], t_end, tap)?;
            stats.integrator = IntegratorKind::Newmark;
            stats.steps = st.steps;
            stats.newton_iterations = st.newton_iterations;
            stats.max_newton_iterations = st.max_newton_iterations;
            stats.evaluations = st.newton_iterations;
            stats.breakpoints = st.breakpoints_crossed;
        }
        Integrator::Rk45(s) => {
            let mut settings = s.clone();
            settings.output = OutputGrid::Uniform {
                start_s: plan.record_start_s,
                interval_s: plan.sample_interval_s,
            };
            tap.next = plan.first_sample;
            let mut rk = Rk45::new(settings).map_err(settings_error)?;
            let t_end = plan.record_end_s + 0.25 * plan.sample_interval_s;
            let y0 = [x0[0], x0[1], 0.0, 0.0];
            let st = rk.integrate(model, 0.0, &y0, t_end, tap)?;
            stats.integrator = IntegratorKind::Rk45;
            stats.steps = st.accepted;
            stats.rejected_steps = st.rejected;
            stats.evaluations = st.evaluations;
            stats.breakpoints = st.breakpoints_crossed;
        }
    }
    Ok(())
}
