//! Every `.wgsl` parses and validates with naga (no GPU needed), and every struct shared with
//! the Rust side has the same size and member offsets as its `#[repr(C)]` twin.

use caudal::engine::gpu::layout::{GpuAcc, GpuState, Params, RunUniform};
use std::mem::{offset_of, size_of};

fn module(path: &std::path::Path) -> naga::Module {
    let src = std::fs::read_to_string(path).unwrap();
    let module = naga::front::wgsl::parse_str(&src)
        .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.emit_to_string(&src)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::default(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.emit_to_string(&src)));
    module
}

#[test]
fn every_shader_validates() {
    let mut n = 0;
    for e in std::fs::read_dir("shaders").unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "wgsl") {
            module(&p);
            n += 1;
        }
    }
    assert!(n >= 1, "no shaders found");
}

/// (member name, Rust offset) for each shared struct, checked against naga's layout.
fn check(module: &naga::Module, name: &str, size: usize, members: &[(&str, usize)]) {
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let (handle, ty) = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("struct {name} not in the shader"));
    let naga::TypeInner::Struct {
        members: wgsl,
        span,
    } = &ty.inner
    else {
        panic!("{name} is not a struct");
    };
    assert_eq!(
        *span as usize, size,
        "{name}: WGSL size {span} vs Rust {size}"
    );
    assert_eq!(layouter[handle].size as usize, size);
    assert_eq!(wgsl.len(), members.len(), "{name}: member count");
    for (m, (rust_name, rust_off)) in wgsl.iter().zip(members) {
        assert_eq!(m.name.as_deref(), Some(*rust_name), "{name}: member order");
        assert_eq!(
            m.offset as usize, *rust_off,
            "{name}.{rust_name}: WGSL offset {} vs Rust {rust_off}",
            m.offset
        );
    }
}

#[test]
fn shared_structs_match_their_rust_twins() {
    let m = module(std::path::Path::new("shaders/step.wgsl"));
    macro_rules! members {
        ($t:ty; $($f:ident),*) => { &[$((stringify!($f), offset_of!($t, $f))),*] };
    }
    check(
        &m,
        "Params",
        size_of::<Params>(),
        members!(Params; m_inv, m_inv_planar, m_a, inertia, mass, com, cob, weight, buoyancy, k_axial, drag_x, k_lateral, k_vertical, caudal, transmission, has_pectoral, pectoral, inputs, window_start, prev_start, sample_every, phase0, cycles_per_step, transmission_kind, fin_offset, fin_len, fin_period, ref_offset, ref_len, ref_steps_per_frame, _padding),
    );
    check(
        &m,
        "InstanceState",
        size_of::<GpuState>(),
        members!(GpuState; s),
    );
    check(
        &m,
        "Acc",
        size_of::<GpuAcc>(),
        members!(GpuAcc; sums, max_alpha, diverged_at, diverged_kind, tracked, _padding),
    );
    check(
        &m,
        "Run",
        size_of::<RunUniform>(),
        members!(RunUniform; k0, k1, n, planar, dt, n_samples, _padding0, _padding1),
    );
    assert_eq!(size_of::<Params>() % 16, 0);
}
