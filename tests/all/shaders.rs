//! The kernel as compiled (the prelude generated from Rust, then `shaders/step.wgsl`) parses and
//! validates with naga (no GPU needed), and every struct shared with the Rust side, nested ones
//! included, has the same member names, order, offsets and size in naga's layout as its
//! `#[repr(C)]` twin. The constants the prelude declares are the Rust ones.

use caudal::engine::gpu::layout::{
    CaudalGpu, EffectsGpu, GpuAcc, GpuState, InputsGpu, KahanSum, Member, Params, PectoralGpu,
    RunUniform, SumsGpu, TransmissionGpu,
};
use caudal::engine::gpu::wgsl;
use std::mem::size_of;

fn module(name: &str, src: &str) -> naga::Module {
    let module = naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::default(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)));
    module
}

#[test]
fn the_assembled_kernel_validates() {
    module("prelude + shaders/step.wgsl", &wgsl::source());
    module(
        "the lean kernel's prelude + shaders/step.wgsl",
        &wgsl::source_for(wgsl::Kernel::Lean),
    );
    module(
        "prelude + shaders/step.wgsl + shaders/probe.wgsl",
        &wgsl::probe_source(),
    );
    // No shader file escapes: each one in shaders/ is part of what is validated above.
    let all = wgsl::probe_source();
    let mut n = 0;
    for e in std::fs::read_dir("shaders").unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "wgsl") {
            let body = std::fs::read_to_string(&p).unwrap();
            assert!(
                all.contains(&body),
                "{} is not compiled anywhere",
                p.display()
            );
            n += 1;
        }
    }
    assert_eq!(n, 2, "expected step.wgsl and probe.wgsl");
}

#[test]
fn the_shader_declares_no_shared_struct_or_constant_itself() {
    let body = caudal::engine::gpu::STEP_WGSL;
    for name in [
        "Params",
        "GpuState",
        "GpuAcc",
        "RunUniform",
        "CaudalGpu",
        "SumsGpu",
    ] {
        assert!(
            !body.contains(&format!("struct {name} ")),
            "{name} is declared in step.wgsl"
        );
    }
    for c in [
        "N_STATIONS",
        "PITCH_LIMIT",
        "WORKGROUP_SIZE",
        "TRANSMISSION_RECORDED",
    ] {
        assert!(
            !body.contains(&format!("const {c}")),
            "{c} is declared in step.wgsl"
        );
    }
}

/// Checks struct `name` of the module against its Rust members.
fn check(module: &naga::Module, name: &str, size: usize, members: &[Member]) {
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
    for (m, (rust_name, _, rust_off, rust_size)) in wgsl.iter().zip(members) {
        assert_eq!(m.name.as_deref(), Some(*rust_name), "{name}: member order");
        assert_eq!(
            m.offset as usize, *rust_off,
            "{name}.{rust_name}: WGSL offset {} vs Rust {rust_off}",
            m.offset
        );
        assert_eq!(
            layouter[m.ty].size as usize, *rust_size,
            "{name}.{rust_name}: WGSL size vs Rust"
        );
    }
}

#[test]
fn shared_structs_match_their_rust_twins() {
    let m = module("kernel", &wgsl::source());
    check(&m, "CaudalGpu", size_of::<CaudalGpu>(), CaudalGpu::MEMBERS);
    check(
        &m,
        "TransmissionGpu",
        size_of::<TransmissionGpu>(),
        TransmissionGpu::MEMBERS,
    );
    check(
        &m,
        "PectoralGpu",
        size_of::<PectoralGpu>(),
        PectoralGpu::MEMBERS,
    );
    check(&m, "InputsGpu", size_of::<InputsGpu>(), InputsGpu::MEMBERS);
    check(
        &m,
        "EffectsGpu",
        size_of::<EffectsGpu>(),
        EffectsGpu::MEMBERS,
    );
    check(&m, "KahanSum", size_of::<KahanSum>(), KahanSum::MEMBERS);
    check(&m, "SumsGpu", size_of::<SumsGpu>(), SumsGpu::MEMBERS);
    check(&m, "Params", size_of::<Params>(), Params::MEMBERS);
    check(&m, "GpuState", size_of::<GpuState>(), GpuState::MEMBERS);
    check(&m, "GpuAcc", size_of::<GpuAcc>(), GpuAcc::MEMBERS);
    check(
        &m,
        "RunUniform",
        size_of::<RunUniform>(),
        RunUniform::MEMBERS,
    );
    assert_eq!(size_of::<Params>() % 16, 0);
    assert_eq!(size_of::<Params>(), 864);
    assert_eq!(size_of::<GpuAcc>() % 8, 0);
}

#[test]
fn prelude_constants_are_the_rust_ones() {
    let p = wgsl::prelude();
    let m = module("kernel", &wgsl::source());
    let konst = |name: &str| -> f64 {
        let (_, c) = m
            .constants
            .iter()
            .find(|(_, c)| c.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("constant {name} missing:\n{p}"));
        match m.global_expressions[c.init] {
            naga::Expression::Literal(naga::Literal::U32(v)) => v as f64,
            naga::Expression::Literal(naga::Literal::F32(v)) => v as f64,
            ref e => panic!("{name}: {e:?}"),
        }
    };
    use caudal::engine::gpu::layout as l;
    assert_eq!(
        konst("N_STATIONS"),
        caudal::model::drag::DRAG_STATIONS as f64
    );
    assert_eq!(konst("STATE_LEN"), caudal::model::swimmer::STATE_LEN as f64);
    assert_eq!(
        konst("PITCH_LIMIT"),
        caudal::model::frames::PITCH_LIMIT_RAD as f32 as f64
    );
    assert_eq!(konst("WORKGROUP_SIZE"), l::WORKGROUP_SIZE as f64);
    assert_eq!(
        konst("TRANSMISSION_RECORDED"),
        l::TRANSMISSION_RECORDED as f64
    );
    assert_eq!(konst("DIVERGED_NON_FINITE"), l::DIVERGED_NON_FINITE as f64);
}
