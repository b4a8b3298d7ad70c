//! A plant step allocates nothing: a counting global allocator sees zero allocations while
//! every integrator steps (and while outputs and the energy ledger are read).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use stewart_model::{hold_voltages, Integrator, Params, Plant};

struct CountingAllocator;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Count only on the test's own thread (the test harness allocates on others).
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

fn count() {
    if COUNTING.with(Cell::get) {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
    }
}

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn stepping_allocates_nothing() {
    COUNTING.with(|c| c.set(true));
    let params = Params::default();
    let home = params.home.as_pose();
    let volts = hold_voltages(&params, &home).unwrap();
    for (integrator, h) in [
        (Integrator::Euler, 1e-4),
        (Integrator::Rk4, 1e-4),
        (Integrator::Exponential, 1e-3),
    ] {
        let mut plant = Plant::new(&params, integrator, h, home, [0.0; 6]).unwrap();
        let mut lift = volts;
        lift[0] += 0.5;
        let before = ALLOCATIONS.load(Ordering::SeqCst);
        let mut z_sum = 0.0;
        for _ in 0..200 {
            plant.step(&lift, 1e-2).unwrap();
            let outputs = plant.outputs();
            let energy = plant.energy();
            z_sum += outputs.pose[2] + energy.kinetic_j;
        }
        let after = ALLOCATIONS.load(Ordering::SeqCst);
        assert!(z_sum.is_finite());
        assert_eq!(
            after - before,
            0,
            "{integrator}: {} allocations",
            after - before
        );
    }
    // The counter works: an allocation is seen.
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    let v = std::hint::black_box(vec![1u8; 16]);
    assert!(ALLOCATIONS.load(Ordering::SeqCst) > before && v.len() == 16);
}
