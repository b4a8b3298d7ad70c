//! The benchmarks' clock: the benchmark thread's own CPU time (`CLOCK_THREAD_CPUTIME_ID`), so
//! that time while the thread is preempted on the shared machine is not counted, or wall-clock
//! time when `STEWART_BENCH_WALL_CLOCK` is set.

#[path = "../cpu_clock/mod.rs"]
mod cpu_clock;

use std::time::Duration;

use criterion::measurement::{Measurement, ValueFormatter, WallTime};
use criterion::Criterion;

/// CPU time consumed by the calling thread, or wall-clock time when
/// `STEWART_BENCH_WALL_CLOCK` is set.
pub struct BenchTime {
    wall: WallTime,
    wall_clock: bool,
    origin: std::time::Instant,
}

impl BenchTime {
    fn now(&self) -> Duration {
        if self.wall_clock {
            return self.origin.elapsed();
        }
        cpu_clock::thread_cpu_time()
    }
}

impl Measurement for BenchTime {
    type Intermediate = Duration;
    type Value = Duration;

    fn start(&self) -> Duration {
        self.now()
    }

    fn end(&self, start: Duration) -> Duration {
        self.now().saturating_sub(start)
    }

    fn add(&self, a: &Duration, b: &Duration) -> Duration {
        *a + *b
    }

    fn zero(&self) -> Duration {
        Duration::ZERO
    }

    fn to_f64(&self, value: &Duration) -> f64 {
        value.as_nanos() as f64
    }

    fn formatter(&self) -> &dyn ValueFormatter {
        self.wall.formatter()
    }
}

/// Criterion with [`BenchTime`], `measurement` s per benchmark after 1 s of warm-up.
pub fn criterion(measurement: Duration, samples: usize) -> Criterion<BenchTime> {
    Criterion::default()
        .with_measurement(BenchTime {
            wall: WallTime,
            wall_clock: std::env::var_os("STEWART_BENCH_WALL_CLOCK").is_some(),
            origin: std::time::Instant::now(),
        })
        .measurement_time(measurement)
        .warm_up_time(Duration::from_secs(1))
        .sample_size(samples)
}
