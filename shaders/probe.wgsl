// Function-by-function probe of the kernel: one invocation per instance evaluates each device
// function that has a Rust twin at the instance's state and writes its outputs, so
// tests/gpu_functions.rs can compare every function with its f64 twin on its own (the whole
// runs are compared by tests/gpu_agreement.rs). Compiled after the prelude and step.wgsl
// (engine::gpu::wgsl::probe_source); the production pipeline does not include it.
//
// Output per instance (PROBE_OUT values, engine::gpu::PROBE_OUT):
//   [0, 4)   fin_motion: theta_tp, h, h_dot, theta      caudal_fin.rs Transmission::motion
//   [4, 8)   caudal_load: fx, fy, n, alpha             caudal_fin.rs CaudalFin::load
//   [8, 14)  pectoral_load (0 without pectoral fins)    pectoral_fin.rs PectoralFins::load
//   [14, 17) drag_planar                                drag.rs BodyDrag::load_planar
//   [17, 19) drag_vertical (heave, pitch rows)          drag.rs BodyDrag::load rows 2, 4
//   [19, 25) coriolis                                   rigid_body.rs MassProperties::coriolis
//   [25, 31) kirchhoff                                  added_mass.rs AddedMass::kirchhoff
//   [31, 46) derivative, 6-DOF; [46] its gimbal flag   swimmer.rs Swimmer::derivative
//   [47, 62) derivative, planar; [62] its flag
//   [63, 68) effects_load: X, Y, Z, M, N               effects/mod.rs Effects::load rows 0, 1, 2, 4, 5
//   [68]     heave_acceleration                          caudal_fin.rs Transmission::heave_acceleration
//   (caudal_load takes the state's lagging half x_α and separated share σ_d: CaudalFin::load_at)

const PROBE_OUT: u32 = 72u;

@group(0) @binding(9) var<storage, read> probe_in: array<GpuState>;
@group(0) @binding(10) var<storage, read_write> probe_out: array<f32>;

@compute @workgroup_size(WORKGROUP_SIZE)
fn probe(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= arrayLength(&probe_in)) {
        return;
    }
    I = i;
    var s: array<f32, STATE_LEN>;
    for (var k = 0u; k < STATE_LEN; k++) {
        s[k] = probe_in[i].s[k];
    }
    let v = vec3<f32>(s[6], s[7], s[8]);
    let w = vec3<f32>(s[9], s[10], s[11]);
    let o = i * PROBE_OUT;
    let m = fin_motion(s[12]);
    probe_out[o + 0u] = m.theta_tp;
    probe_out[o + 1u] = m.h;
    probe_out[o + 2u] = m.h_dot;
    probe_out[o + 3u] = m.theta;
    let f = caudal_load(v.x, v.y, w.z, m, s[13], s[14]);
    probe_out[o + 4u] = f.fx;
    probe_out[o + 5u] = f.fy;
    probe_out[o + 6u] = f.n;
    probe_out[o + 7u] = f.alpha;
    // As in derivative: the pectoral load only where the design has pectoral fins.
    var pl: array<f32, 6>;
    if (params[i].has_pectoral != 0u) {
        pl = pectoral_load(v, w);
    }
    let c = coriolis(v, w);
    let kc = kirchhoff(v, w);
    for (var k = 0u; k < 6u; k++) {
        probe_out[o + 8u + k] = pl[k];
        probe_out[o + 19u + k] = c[k];
        probe_out[o + 25u + k] = kc[k];
    }
    let dp = drag_planar(v.x, v.y, w.z);
    probe_out[o + 14u] = dp.x;
    probe_out[o + 15u] = dp.y;
    probe_out[o + 16u] = dp.z;
    let dv = drag_vertical(v.z, w.y);
    probe_out[o + 17u] = dv.x;
    probe_out[o + 18u] = dv.y;
    let d6 = derivative(s, false);
    let dpl = derivative(s, true);
    for (var k = 0u; k < STATE_LEN; k++) {
        probe_out[o + 31u + k] = d6.d[k];
        probe_out[o + 47u + k] = dpl.d[k];
    }
    probe_out[o + 46u] = f32(d6.ok);
    probe_out[o + 62u] = f32(dpl.ok);
    let el = effects_load(s, relative_velocity(s), m);
    probe_out[o + 63u] = el[0];
    probe_out[o + 64u] = el[1];
    probe_out[o + 65u] = el[2];
    probe_out[o + 66u] = el[4];
    probe_out[o + 67u] = el[5];
    probe_out[o + 68u] = heave_acceleration(s[12]);
}
