//! A fixed-step run allocates only on its first step (the discretization); every later
//! step, and steps alternating between cached sizes, allocate nothing.
//!
//! Allocations are counted per thread, so the test harness's own threads do not count.
//! (The `unsafe` is the `GlobalAlloc` contract of this test-only counting wrapper around
//! `System`; the library itself forbids unsafe code.)

use etsmc::plant::{Plant, PlantParameters};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: the slot may be gone while the thread is being torn down.
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

#[test]
fn steps_after_the_first_allocate_nothing() {
    let mut plant = Plant::new(PlantParameters::section_va(4), 0.0).unwrap();
    let before = allocations();
    plant.step(0.0, 1e-3, 0.1, 0.2, 0.0).unwrap();
    assert!(
        allocations() > before,
        "the first step computes the exponential"
    );

    let before = allocations();
    let mut out = [0.0; 4];
    for k in 1..5000 {
        let t = k as f64 * 1e-3;
        plant.step(t, 1e-3, 0.1, 0.2, 0.01).unwrap();
        plant.x_dot_into(t, 0.1, 0.01, &mut out);
        std::hint::black_box((plant.y(), plant.y_dot(t, 0.1, 0.01), out));
    }
    assert_eq!(allocations(), before, "fixed-step run allocated per step");

    plant.step(5.0, 0.1, 0.0, 0.0, 0.0).unwrap(); // second size: computed once
    let before = allocations();
    let mut t = 5.1;
    for k in 0..1000 {
        let h = if k % 2 == 0 { 1e-3 } else { 0.1 };
        plant.step(t, h, 0.0, 0.0, 0.0).unwrap();
        t += h;
    }
    assert_eq!(allocations(), before, "alternating cached sizes allocated");
}
