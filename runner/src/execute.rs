//! Runs one scenario: the plant (stewart-model) in closed loop with a controller target,
//! sample by sample in simulation time. At sample k (t = k·T): read the plant, send measured
//! and reference leg lengths, receive six voltages, record the row, then hold the voltages for
//! one period (zero-order hold) while the plant integrates with its own step h.

use crate::bounds::{BoundContext, FinalReference};
use crate::fault::link::FaultyLink;
use crate::fault::PlantFaults;
use crate::judge::Judge;
use crate::progress::ScenarioProgress;
use crate::record::scene::SceneGeometry;
use crate::record::{Recorder, RunMetadata};
use crate::report::{ScenarioReport, Verdict};
use crate::scenario::Scenario;
use crate::signals::{SampleRow, SignalGroup, SignalId, SIGNAL_COUNT};
use crate::target::{ControllerLink, Exchange};
use std::path::PathBuf;
use stewart_model::{inverse_kinematics, Geometry, Plant, PlantError, PlantOptions};
use stewart_protocol::{Handshake, Pacing, PlantSample};

/// Where and whether to record.
#[derive(Debug, Clone)]
pub struct RunOptions {
    pub out_dir: PathBuf,
    pub record: bool,
    pub target_name: String,
    /// Lockstep (reproducible) or real time (wall-clock schedule, PROTOCOL.md §5.3).
    pub pacing: Pacing,
    /// Serial baud rate: sets the wire-limited loop rate in the timing summary.
    pub baud: u32,
    /// The pipelined mode (PROTOCOL.md §13): its frame sizes and name in the timing summary.
    pub pipelined: bool,
    /// Live views (`--rerun-live`, `--foxglove-live`).
    pub live: crate::viz::live::LiveOptions,
}

/// A failure that prevents a run from completing (as opposed to a violated bound).
#[derive(Debug, Clone, PartialEq)]
pub struct RunError(pub String);

/// Builds the plant for a scenario (also used by validation to surface model checks early).
pub fn build_plant(scenario: &Scenario) -> Result<Plant, String> {
    let options = PlantOptions {
        screw_friction: scenario.screw_friction,
        driver: scenario.driver,
        ..PlantOptions::default()
    };
    Plant::with_options(
        &scenario.params,
        scenario.integrator,
        scenario.plant_step_s,
        scenario.initial_pose,
        scenario.initial_pose_rate,
        options,
    )
    .map_err(|e| e.to_string())
}

/// The integrator's name as written in scenarios.
pub fn integrator_name(scenario: &Scenario) -> String {
    serde_json::to_value(scenario.integrator)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_else(|| format!("{:?}", scenario.integrator))
}

fn set_group(row: &mut SampleRow, group: SignalGroup, values: &[f64]) {
    let offset = SignalId::new(group, 0).column();
    row[offset..offset + values.len()].copy_from_slice(values);
}

/// Runs the scenario to the end (or until the plant diverges) and judges it.
pub fn run_scenario(
    scenario: &Scenario,
    link: &mut dyn ControllerLink,
    options: &RunOptions,
    progress: &ScenarioProgress,
) -> Result<ScenarioReport, RunError> {
    let mut plant = build_plant(scenario).map_err(RunError)?;
    let mut plant_faults =
        PlantFaults::new(&scenario.faults, &scenario.params, scenario.seed).map_err(RunError)?;
    let mut faulty_link = FaultyLink::new(
        link,
        &scenario.faults.link,
        scenario.seed,
        scenario.controller_period_s,
    );
    let link = &mut faulty_link;
    let geometry = Geometry::from_params(&scenario.params);
    let period_s = scenario.controller_period_s;
    link.handshake(&Handshake {
        period_us: (period_s * 1e6).round() as u32,
        pacing: options.pacing,
        pose_stream: false,
        controller: scenario.controller.clone(),
    })
    .map_err(|e| RunError(format!("handshake failed: {e}")))?;

    let mut recorder = if options.record {
        let metadata = RunMetadata {
            scenario_name: scenario.name.clone(),
            scenario_yaml: scenario.yaml_text.clone(),
            params_json: serde_json::to_string(&scenario.params).unwrap_or_default(),
            integrator: integrator_name(scenario),
            plant_step_s: scenario.plant_step_s,
            controller_period_s: period_s,
            target: options.target_name.clone(),
            pacing: crate::target::timing::mode_pacing_name(options.pacing, options.pipelined)
                .to_string(),
        };
        let scene = SceneGeometry {
            base_joints_m: geometry.base_joints_m,
            platform_joints_m: geometry.platform_joints_m,
        };
        let path = options.out_dir.join(format!("{}.mcap", scenario.name));
        let robot_description = crate::record::robot::urdf(&scenario.params);
        Some(Recorder::create(&path, &metadata, scene, &robot_description).map_err(RunError)?)
    } else {
        None
    };

    let mut live = crate::viz::live::LiveRun::start(&options.live, scenario, &options.target_name)
        .map_err(RunError)?;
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
        plant_faults
            .change_plant(t_s, &mut plant)
            .map_err(RunError)?;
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
                let kept = match recorder.map(|r| r.finish()) {
                    Some(Ok(())) => format!(
                        "; recording kept up to t = {} s",
                        crate::format::seconds(judge.end_s().unwrap_or(0.0))
                    ),
                    Some(Err(m)) => format!("; the recording could not be finished: {m}"),
                    None => String::new(),
                };
                return Err(RunError(format!(
                    "target error at t = {} s: {e}{kept}",
                    crate::format::seconds(t_s)
                )));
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
        if let Some(recorder) = recorder.as_mut() {
            recorder
                .record(&row)
                .map_err(|e| RunError(format!("cannot write the MCAP recording: {e}")))?;
            for event in plant_faults.events.iter().chain(&link.events) {
                recorder
                    .record_fault(event)
                    .map_err(|e| RunError(format!("cannot write the MCAP recording: {e}")))?;
            }
        }
        plant_faults.events.clear();
        link.events.clear();
        live.record(&row).map_err(RunError)?;
        judge.push(&row);
        progress.sample(k);
        if k == periods {
            break;
        }
        if let Some(signal) = crate::interrupt::requested() {
            // Stopped by SIGINT/SIGTERM: the recording ends at this sample, finished.
            let kept = match recorder.map(|r| r.finish_interrupted(signal.name(), t_s)) {
                Some(Ok(())) => format!(
                    "; recording kept up to t = {} s",
                    crate::format::seconds(t_s)
                ),
                Some(Err(e)) => format!("; the recording could not be finished: {e}"),
                None => String::new(),
            };
            crate::interrupt::note_stopped();
            live.finish().map_err(RunError)?;
            return Err(RunError(format!(
                "interrupted by {} at t = {} s of {} s{kept}",
                signal.name(),
                crate::format::seconds(t_s),
                scenario.duration_s
            )));
        }
        let applied_v = plant_faults.actuate(t_s, &voltages_v);
        if let Err(error) = plant.step(&applied_v, period_s) {
            divergence = Some(describe_divergence(&error));
            break;
        }
    }
    live.finish().map_err(RunError)?;
    if let Some(recorder) = recorder {
        recorder
            .finish()
            .map_err(|e| RunError(format!("cannot finish the MCAP recording: {e}")))?;
    }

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
        compare: crate::report::law_comparison::ComparedLaw::of(scenario),
        faults: (!scenario.faults.is_empty())
            .then(|| plant_faults.counts.merged(&faulty_link.counts)),
        timing: judgement.timing,
        wall_time_s: 0.0,
    })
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
