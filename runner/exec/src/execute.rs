//! Runs one scenario: the plant (stewart-model) in closed loop with a controller target,
//! sample by sample in simulation time. At sample k (t = k·T): read the plant, send measured
//! and reference leg lengths, receive six voltages, record the row, then hold the voltages for
//! one period (zero-order hold) while the plant integrates with its own step h.

use crate::fault::link::FaultyLink;
use crate::fault::{FaultError, PlantFaults};
use crate::judge::Judge;
use crate::observer::{Cut, ObserverError, Observers};
use crate::run_report::{ScenarioReport, Verdict};
use crate::scheduling::Scheduling;
use crate::target::{ControllerLink, Exchange, LinkError};
use stewart_model::{inverse_kinematics, Geometry, ModelError, PlantError};
use stewart_protocol::{Handshake, Pacing, PlantSample};
use stewart_scenario::bounds::{BoundContext, FinalReference};
use stewart_scenario::format::seconds;
use stewart_scenario::plant::{build_plant, integrator_name};
use stewart_scenario::scenario::Scenario;
use stewart_scenario::signals::{SampleRow, SignalGroup, SignalId, SIGNAL_COUNT};

/// How a run talks to its target.
#[derive(Debug, Clone)]
pub struct RunOptions {
    pub target_name: String,
    /// Lockstep (reproducible) or real time (wall-clock schedule, PROTOCOL.md §5.3).
    pub pacing: Pacing,
    /// Serial baud rate: sets the wire-limited loop rate in the timing summary.
    pub baud: u32,
    /// The pipelined mode (PROTOCOL.md §13): its frame sizes and name in the timing summary.
    pub pipelined: bool,
}

impl RunOptions {
    /// The options of a run of `scenario` in a batch with these options: the pipelined mode
    /// when the batch asks for it (`--pacing pipelined*`) or the scenario declares it
    /// (`link.mode: pipelined`); the pacing within the mode is the batch's.
    pub fn for_scenario(&self, scenario: &Scenario) -> RunOptions {
        RunOptions {
            pipelined: self.pipelined || scenario.declares_pipelined(),
            ..self.clone()
        }
    }
}

/// A failure that prevents a run from completing (as opposed to a violated bound); the run's
/// verdict is then `error` with this message.
#[derive(Debug, Clone)]
pub enum RunError {
    /// The model refused the scenario's plant.
    Plant(ModelError),
    /// A fault could not be set up or applied.
    Fault(FaultError),
    /// The target could not be reached.
    Connect(LinkError),
    /// The target did not answer the handshake.
    Handshake(LinkError),
    /// The target failed at the exchange of the sample at `t_s`; `kept` says what the
    /// observers kept of the run.
    Target {
        t_s: f64,
        error: LinkError,
        kept: String,
    },
    /// SIGINT or SIGTERM stopped the run after its sample at `t_s`.
    Interrupted {
        signal: &'static str,
        t_s: f64,
        duration_s: f64,
        kept: String,
    },
    /// An observer (the recording, a live view) failed.
    Observer(ObserverError),
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunError::Plant(e) => write!(f, "{e}"),
            RunError::Fault(e) => write!(f, "{e}"),
            RunError::Observer(e) => write!(f, "{e}"),
            RunError::Connect(e) => write!(f, "{e}"),
            RunError::Handshake(e) => write!(f, "handshake failed: {e}"),
            RunError::Target { t_s, error, kept } => {
                write!(f, "target error at t = {} s: {error}{kept}", seconds(*t_s))
            }
            RunError::Interrupted {
                signal,
                t_s,
                duration_s,
                kept,
            } => write!(
                f,
                "interrupted by {signal} at t = {} s of {duration_s} s{kept}",
                seconds(*t_s)
            ),
        }
    }
}

impl std::error::Error for RunError {}

impl From<FaultError> for RunError {
    fn from(error: FaultError) -> Self {
        RunError::Fault(error)
    }
}

impl From<ObserverError> for RunError {
    fn from(error: ObserverError) -> Self {
        RunError::Observer(error)
    }
}

fn set_group(row: &mut SampleRow, group: SignalGroup, values: &[f64]) {
    let offset = SignalId::new(group, 0).column();
    row[offset..offset + values.len()].copy_from_slice(values);
}

/// Runs the scenario to the end (or until the plant diverges) and judges it. The observers
/// (recorder, live views, progress) are opened once the target answered the handshake, so that
/// a run whose target does not answer leaves no recording; `open_observers` is told the loop
/// thread's scheduling in real-time pacing on a hardware target (`None` otherwise).
pub fn run_scenario<'o>(
    scenario: &Scenario,
    link: &mut dyn ControllerLink,
    options: &RunOptions,
    open_observers: impl FnOnce(Option<Scheduling>) -> Result<Observers<'o>, RunError>,
) -> Result<ScenarioReport, RunError> {
    let mut plant = build_plant(scenario).map_err(RunError::Plant)?;
    let mut plant_faults = PlantFaults::new(&scenario.faults, &scenario.params, scenario.seed)?;
    let mut faulty_link = FaultyLink::new(
        link,
        &scenario.faults.link,
        scenario.seed,
        scenario.controller_period_s,
    );
    let link = &mut faulty_link;
    let geometry = Geometry::from_params(&scenario.params);
    let period_s = scenario.controller_period_s;
    // Real-time pacing on a hardware target: this thread paces the loop (crate::scheduling).
    let real_time = (options.pacing == Pacing::RealTime && options.target_name != "sim")
        .then(crate::scheduling::RealTimeThread::enter);
    link.handshake(&Handshake {
        period_us: (period_s * 1e6).round() as u32,
        pacing: options.pacing,
        pose_stream: false,
        controller: scenario.controller.clone(),
    })
    .map_err(RunError::Handshake)?;

    let mut observers = open_observers(real_time.as_ref().map(|r| r.scheduling()))?;
    let periods = scenario.period_count();
    let mut judge = Judge::new(
        &scenario.bounds,
        final_reference(scenario, &geometry, periods),
    );
    let mut divergence = None;
    // The reference pose of the previous sample and its leg lengths (eq. 7).
    let mut last_reference: Option<([f64; 6], [f64; 6])> = None;
    // Every column is written each period; after the loop it holds the last sample.
    let mut row: SampleRow = [0.0; SIGNAL_COUNT];
    for k in 0..=periods {
        let t_s = sample_time_s(k, period_s);
        plant_faults.change_plant(t_s, &mut plant)?;
        plant_faults.note_actuator_starts(t_s, period_s);
        let mut outputs = plant.outputs();
        outputs.measured_leg_length_m = plant_faults.sense(&outputs.measured_leg_length_m);
        let reference_pose = scenario.reference.pose_at(t_s);
        // IK is a pure function of the pose, and most references hold still between steps;
        // reused only for the same pose bit for bit, so that every row's reference legs are
        // those of its own pose (as the judge's final reference is).
        let reference_leg_m = match last_reference {
            Some((pose, legs_m)) if same_bits(&pose, &reference_pose) => legs_m,
            _ => {
                let legs_m = inverse_kinematics(&geometry, &reference_pose).length_m;
                last_reference = Some((reference_pose, legs_m));
                legs_m
            }
        };
        let sample = PlantSample::from_si(
            k as u16,
            t_s,
            &outputs.measured_leg_length_m,
            &reference_leg_m,
        );
        let Exchange { command, timing } = match link.exchange(&sample) {
            Ok(exchange) => exchange,
            Err(e) => {
                // Keep the recording up to the cut: finish the MCAP before reporting.
                let kept = cut_observers(&mut observers, Cut::TargetError)?;
                return Err(RunError::Target {
                    t_s,
                    error: e,
                    kept,
                });
            }
        };
        let voltages_v = command.voltages_v();
        let energy = plant.energy();

        row[0] = t_s;
        set_group(&mut row, SignalGroup::Pose, &outputs.pose);
        set_group(&mut row, SignalGroup::PoseRate, &outputs.pose_rate);
        set_group(&mut row, SignalGroup::Reference, &reference_pose);
        let error: [f64; 6] = std::array::from_fn(|i| reference_pose[i] - outputs.pose[i]);
        set_group(&mut row, SignalGroup::Error, &error);
        set_group(&mut row, SignalGroup::LegLength, &outputs.leg_length_m);
        set_group(&mut row, SignalGroup::LegRate, &outputs.leg_rate_m_s);
        set_group(&mut row, SignalGroup::ReferenceLeg, &reference_leg_m);
        let leg_error: [f64; 6] =
            std::array::from_fn(|i| reference_leg_m[i] - outputs.measured_leg_length_m[i]);
        set_group(&mut row, SignalGroup::LegError, &leg_error);
        set_group(
            &mut row,
            SignalGroup::MeasuredLeg,
            &outputs.measured_leg_length_m,
        );
        set_group(&mut row, SignalGroup::Current, &outputs.current_a);
        set_group(&mut row, SignalGroup::Voltage, &voltages_v);
        set_group(&mut row, SignalGroup::Force, &outputs.actuator_force_n);
        set_group(
            &mut row,
            SignalGroup::Energy,
            &[
                energy.kinetic_j,
                energy.potential_j,
                energy.magnetic_j,
                energy.electrical_in_j,
                energy.copper_loss_j,
                energy.friction_loss_j,
            ],
        );
        set_group(
            &mut row,
            SignalGroup::Timing,
            &[
                timing.period_s,
                timing.jitter_s,
                timing.round_trip_s,
                timing.compute_s,
                f64::from(timing.retransmissions),
                f64::from(timing.misses),
                f64::from(timing.late_commands),
                f64::from(timing.backlog_bytes),
            ],
        );
        set_group(
            &mut row,
            SignalGroup::DriverVoltage,
            &plant.applied_voltages_v(),
        );
        let limiting = plant.current_limiting();
        set_group(
            &mut row,
            SignalGroup::DriverLimiting,
            &limiting.map(|on| f64::from(u8::from(on))),
        );
        plant_faults.events.append(&mut link.events);
        for observer in observers.iter_mut() {
            observer.sample(k, &row, &plant_faults.events)?;
        }
        plant_faults.events.clear();
        judge.push(&row);
        if k == periods {
            break;
        }
        if let Some(signal) = crate::interrupt::requested() {
            // Stopped by SIGINT/SIGTERM: the recording ends at this sample, finished.
            let kept = cut_observers(
                &mut observers,
                Cut::Interrupted {
                    signal: signal.name(),
                    t_s,
                },
            )?;
            crate::interrupt::note_stopped();
            return Err(RunError::Interrupted {
                signal: signal.name(),
                t_s,
                duration_s: scenario.duration_s,
                kept,
            });
        }
        let applied_v = plant_faults.actuate(t_s, &voltages_v);
        if let Err(error) = plant.step(&applied_v, period_s) {
            divergence = Some(describe_divergence(&error));
            break;
        }
    }
    for observer in observers.iter_mut() {
        observer.complete()?;
    }
    drop(observers);

    let context = BoundContext {
        stroke_min_m: scenario.params.leg.stroke_min_m,
        stroke_max_m: scenario.params.leg.stroke_max_m,
        supply_v: scenario.params.drive.supply_voltage_v,
        divergence,
    };
    let mut judgement = judge.finish(
        &row,
        &context,
        options.pacing,
        options.baud,
        options.target_name != "sim",
    );
    if options.pipelined {
        if let Some(timing) = judgement.timing.as_mut() {
            timing.set_pipelined(options.pacing, options.baud);
        }
    }
    if let (Some(timing), Some(real_time)) = (judgement.timing.as_mut(), &real_time) {
        timing.scheduling = Some(real_time.scheduling().name());
    }
    let all_held = judgement.bounds.iter().all(|b| b.pass);
    Ok(ScenarioReport {
        name: scenario.name.clone(),
        file: scenario.file.display().to_string(),
        description: scenario.description.clone(),
        expect: scenario.expect,
        verdict: Verdict::judge(scenario.expect, all_held),
        error: None,
        target: options.target_name.clone(),
        integrator: integrator_name(scenario),
        plant_step_s: scenario.plant_step_s,
        controller_period_s: period_s,
        duration_s: scenario.duration_s,
        simulated_s: judgement.simulated_s,
        samples: judgement.samples,
        bounds: judgement.bounds,
        metrics: judgement.metrics,
        variant: None,
        compare: crate::run_report::ComparedLaw::of(scenario),
        faults: (!scenario.faults.is_empty())
            .then(|| plant_faults.counts.merged(&faulty_link.counts)),
        timing: judgement.timing,
        wall_time_s: 0.0,
    })
}

/// Tells every observer that the run was cut; what they kept, for the run's error.
fn cut_observers(observers: &mut Observers, cut: Cut) -> Result<String, RunError> {
    let mut kept = String::new();
    for observer in observers.iter_mut() {
        kept.push_str(&observer.cut(cut)?);
    }
    Ok(kept)
}

/// Time of sample `k`, s.
fn sample_time_s(k: u64, period_s: f64) -> f64 {
    k as f64 * period_s
}

/// The reference at the run's last sample (t = periods × period), computed as the row computes
/// it: the pose, then its leg lengths (eq. 7).
fn final_reference(scenario: &Scenario, geometry: &Geometry, periods: u64) -> FinalReference {
    let pose = scenario
        .reference
        .pose_at(sample_time_s(periods, scenario.controller_period_s));
    FinalReference {
        pose,
        leg_m: inverse_kinematics(geometry, &pose).length_m,
    }
}

fn same_bits(a: &[f64; 6], b: &[f64; 6]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

fn describe_divergence(error: &PlantError) -> String {
    error.to_string()
}
