//! The plant effects' cost per step as a ratio to the same closed loop without them, timed
//! cycle against cycle: `cargo bench -p stewart-model --bench effects_ratio`.
//!
//! Criterion's `plant_effects/sine_closed_loop` times each case for seconds on end; on a shared
//! virtual machine whose speed drifts (the same `off` cycle's median went from 382 to 527 µs
//! between runs minutes apart), that moves each ratio by tens of percent. Here each cycle of
//! `effects::SineLoop` with an effect case is timed right next to a cycle without effects, the
//! order alternating from pair to pair, both from their warmed state, on the thread's CPU clock;
//! printed per case are the median of the pairs' ratios with its quartiles, and the median time
//! per period of each side.

mod cpu_clock;
mod effects;

use std::time::Duration;

use effects::{SineLoop, SINE_PERIODS};
use stewart_model::{Params, Plant};

/// Timed pairs per case, after [`WARM_UP_PAIRS`] untimed ones.
const PAIRS: usize = 801;
const WARM_UP_PAIRS: usize = 20;

/// The thread CPU time of one cycle of `sine` on a copy of `warm`.
fn cycle_time(sine: &SineLoop, warm: &Plant) -> Duration {
    let mut plant = warm.clone();
    let start = cpu_clock::thread_cpu_time();
    sine.cycle(&mut plant);
    cpu_clock::thread_cpu_time() - start
}

/// The value at quantile `q` of sorted `values` (nearest rank).
fn quantile(values: &[f64], q: f64) -> f64 {
    values[((values.len() - 1) as f64 * q).round() as usize]
}

fn main() {
    let params = Params::default();
    let [(_, off), cases @ ..] = effects::cases();
    let (off_sine, off_warm) = SineLoop::warmed(&params, off);
    println!("case                   ratio (q1 … q3)           off / period   case / period");
    for (name, options) in cases {
        let (sine, warm) = SineLoop::warmed(&params, options);
        let mut ratios = Vec::with_capacity(PAIRS);
        let (mut off_s, mut on_s) = (Vec::with_capacity(PAIRS), Vec::with_capacity(PAIRS));
        for pair in 0..WARM_UP_PAIRS + PAIRS {
            let (t_off, t_on) = if pair % 2 == 0 {
                let t_off = cycle_time(&off_sine, &off_warm);
                (t_off, cycle_time(&sine, &warm))
            } else {
                let t_on = cycle_time(&sine, &warm);
                (cycle_time(&off_sine, &off_warm), t_on)
            };
            if pair >= WARM_UP_PAIRS {
                ratios.push(t_on.as_secs_f64() / t_off.as_secs_f64());
                off_s.push(t_off.as_secs_f64());
                on_s.push(t_on.as_secs_f64());
            }
        }
        for v in [&mut ratios, &mut off_s, &mut on_s] {
            v.sort_by(f64::total_cmp);
        }
        let per_period_ns = |v: &[f64]| quantile(v, 0.5) / SINE_PERIODS as f64 * 1e9;
        println!(
            "{name:<22} {:+6.1} % ({:+.1} … {:+.1} %)   {:8.0} ns    {:8.0} ns",
            (quantile(&ratios, 0.5) - 1.0) * 100.0,
            (quantile(&ratios, 0.25) - 1.0) * 100.0,
            (quantile(&ratios, 0.75) - 1.0) * 100.0,
            per_period_ns(&off_s),
            per_period_ns(&on_s),
        );
    }
}
