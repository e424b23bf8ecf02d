//! Criterion benchmarks of the assembly modes and the workspace maps (issue 7 targets:
//! all modes for one q ≤ 5 µs; a 200×200 conditioning map ≤ 20 ms).
use criterion::{Criterion, criterion_group, criterion_main};
use rpr3_core::{LocusGrid, ModeChangeSettings, Pose, Robot, Vec2, Vec3};
use std::hint::black_box;
use std::time::Duration;

/// The six-mode design of the tests.
#[path = "../tests/common/mod.rs"]
mod common;
use common::ipc_design;

fn modes(c: &mut Criterion) {
    let r = Robot::reference();
    let q = r.leg_lengths(&Pose::new(58.0, 33.0, 0.35));
    assert_eq!(r.assembly_modes(&q).unwrap().len(), 2);
    c.bench_function("assembly_modes_reference_2", |b| {
        b.iter(|| r.assembly_modes(black_box(&q)).unwrap())
    });
    c.bench_function("assembly_modes_scan_reference_2", |b| {
        b.iter(|| r.assembly_modes_scan(black_box(&q)).unwrap())
    });
    c.bench_function("dk_polynomial_reference", |b| {
        b.iter(|| r.direct_kinematics_polynomial(black_box(&q)).unwrap())
    });
    let six = ipc_design();
    let q6 = Vec3::new(14.98, 15.38, 12.0);
    assert_eq!(six.assembly_modes(&q6).unwrap().len(), 6);
    c.bench_function("assembly_modes_six", |b| {
        b.iter(|| six.assembly_modes(black_box(&q6)).unwrap())
    });
    c.bench_function("assembly_modes_detailed_six", |b| {
        b.iter(|| six.assembly_modes_detailed(black_box(&q6)).unwrap())
    });
    c.bench_function("assembly_modes_scan_six", |b| {
        b.iter(|| six.assembly_modes_scan(black_box(&q6)).unwrap())
    });
}

fn workspace(c: &mut Criterion) {
    let r = Robot::reference();
    let grid = LocusGrid {
        x: (0.0, 100.0),
        y: (-10.0, 90.0),
        nx: 200,
        ny: 200,
    };
    c.bench_function("workspace_map_200x200", |b| {
        b.iter(|| r.workspace_map(black_box(0.3), &grid, None).unwrap())
    });
    let map = r.workspace_map(0.3, &grid, None).unwrap();
    c.bench_function("singularity_free_regions_200x200", |b| {
        b.iter(|| black_box(&map).singularity_free_regions())
    });
    c.bench_function("constant_orientation_workspace", |b| {
        b.iter(|| r.constant_orientation_workspace(black_box(0.3)).unwrap())
    });
    c.bench_function("reachable_orientations", |b| {
        b.iter(|| {
            r.reachable_orientations(black_box(&Vec2::new(60.0, 30.0)))
                .unwrap()
        })
    });
    let six = ipc_design();
    let q6 = Vec3::new(14.98, 15.38, 12.0);
    let s = ModeChangeSettings {
        joint_ranges: Some([(5.0, 30.0), (5.0, 30.0), (12.0, 12.0)]),
        nodes: 31,
    };
    let mut g = c.benchmark_group("mode_changes");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    g.bench_function("section_31x31", |b| {
        b.iter(|| six.mode_changes(black_box(&q6), &s, None).unwrap())
    });
    g.finish();
}

criterion_group!(benches, modes, workspace);
criterion_main!(benches);
