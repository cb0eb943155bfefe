// The swimmer's RK4 step on the GPU, in f32: one invocation advances one instance through the
// steps [run.k0, run.k1) with its state in registers, accumulating the summary metrics.
//
// Mirrors, function for function:
//   src/model/swimmer.rs       derivative_and_loads, step_rk4_with_loads
//   src/model/caudal_fin.rs    Transmission::motion, CaudalFin::load
//   src/model/pectoral_fin.rs  PectoralFins::load
//   src/model/drag.rs          BodyDrag::load_planar, BodyDrag::load
//   src/model/hydrostatics.rs  Hydrostatics::load
//   src/model/rigid_body.rs    MassProperties::coriolis
//   src/model/added_mass.rs    AddedMass::kirchhoff
//   src/model/frames.rs        body_from_inertial, euler_rates
//   src/batch/metrics.rs       Accumulator::observe (with compensated sums)
// Differences: the tail phase at step k is set to phase0 + 2π·fract(k·f·dt), the exact
// solution of φ̇ = 2πf that RK4 reproduces in exact arithmetic (summing f32 increments would
// drift, and an unwrapped f32 phase would lose its precision as it grows); divergence is
// detected from the exponent bits, since WGSL lets implementations assume no NaN or infinity.

// The prelude (engine::gpu::wgsl::prelude) declares N_STATIONS, STATE_LEN, PITCH_LIMIT,
// WORKGROUP_SIZE, the kind codes and every struct shared with Rust (Params, GpuState, GpuAcc,
// RunUniform and their members), generated from the Rust declarations. It also picks the
// kernel (wgsl::Kernel): EFFECTS_MASK masks every instance's effect flags, 0 in the lean
// kernel, so the driver compiles the catalog's branches out, and STATE_ACTIVE is how many
// state entries RK4 integrates (the base state's 13 there; the effects' added states, the lag
// and the separated share, keep their start values, as their rates are 0 with the effects
// off).
const PI: f32 = 3.14159265358979;
const TWO_PI: f32 = 6.28318530717959;

@group(0) @binding(0) var<storage, read> params: array<Params>;
@group(0) @binding(1) var<storage, read_write> states: array<GpuState>;
@group(0) @binding(2) var<storage, read_write> accs: array<GpuAcc>;
@group(0) @binding(3) var<storage, read_write> samples: array<f32>;
@group(0) @binding(4) var<uniform> run: RunUniform;
// Recorded fin motions, (θ, h) per sample (Rust: caudal_fin::RecordedFin).
@group(0) @binding(5) var<storage, read> fin_samples: array<f32>;
// Tracking references, (u, v, r) per frame (Rust: batch::Reference).
@group(0) @binding(6) var<storage, read> reference: array<f32>;
// Each compared frame's error, laid out as `reference` (Rust: Accumulator::residuals).
@group(0) @binding(7) var<storage, read_write> residuals: array<f32>;

var<private> I: u32;

// This instance's effect flags, as this kernel sees them (EFFECTS_MASK above).
fn effect_flags() -> u32 {
    return params[I].effects.flags & EFFECTS_MASK;
}

struct Motion {
    theta_tp: f32,
    h: f32,
    h_dot: f32,
    theta: f32,
}

struct FinLoad {
    fx: f32,
    fy: f32,
    n: f32,
    alpha: f32,
    speed: f32,
}

struct Deriv {
    d: array<f32, STATE_LEN>,
    fin: FinLoad,
    h_dot: f32,
    ok: u32,  // 0 ok, 1 gimbal lock
}

fn cross3(a: vec3<f32>, b: vec3<f32>) -> vec3<f32> {
    return cross(a, b);
}

// caudal_fin.rs catmull_rom_segment: the spline segment holding time t (needs fin_len >= 2)
struct Segment {
    f: f32,
    p1: f32,
    p2: f32,
    m1: f32,
    m2: f32,
}

fn recorded_segment(t: f32, k: u32) -> Segment {
    let p = &params[I];
    let n = (*p).fin_len;
    let x = clamp(t / (*p).fin_period, 0.0, f32(n - 1u));
    let i = min(u32(floor(x)), n - 2u);
    let i0 = select(i - 1u, 0u, i == 0u);
    let i3 = min(i + 2u, n - 1u);
    let base = (*p).fin_offset;
    let p0 = fin_samples[(base + i0) * 2u + k];
    let p1 = fin_samples[(base + i) * 2u + k];
    let p2 = fin_samples[(base + i + 1u) * 2u + k];
    let p3 = fin_samples[(base + i3) * 2u + k];
    return Segment(x - f32(i), p1, p2, 0.5 * (p2 - p0), 0.5 * (p3 - p1));
}

// caudal_fin.rs catmull_rom: the recorded fin's channel k (0 θ, 1 h) and its rate at time t
fn recorded(t: f32, k: u32) -> vec2<f32> {
    let p = &params[I];
    if ((*p).fin_len < 2u) {
        return vec2<f32>(fin_samples[(*p).fin_offset * 2u + k], 0.0);
    }
    let g = recorded_segment(t, k);
    let f = g.f;
    let f2 = f * f;
    let f3 = f2 * f;
    let value = (2.0 * f3 - 3.0 * f2 + 1.0) * g.p1 + (f3 - 2.0 * f2 + f) * g.m1 + (-2.0 * f3 + 3.0 * f2) * g.p2 + (f3 - f2) * g.m2;
    let d = (6.0 * f2 - 6.0 * f) * g.p1 + (3.0 * f2 - 4.0 * f + 1.0) * g.m1 + (-6.0 * f2 + 6.0 * f) * g.p2 + (3.0 * f2 - 2.0 * f) * g.m2;
    return vec2<f32>(value, d / (*p).fin_period);
}

// caudal_fin.rs catmull_rom_second: the spline's second derivative
fn recorded_second(t: f32, k: u32) -> f32 {
    let p = &params[I];
    if ((*p).fin_len < 2u) {
        return 0.0;
    }
    let g = recorded_segment(t, k);
    let f = g.f;
    let d2 = (12.0 * f - 6.0) * g.p1 + (6.0 * f - 4.0) * g.m1 + (-12.0 * f + 6.0) * g.p2 + (6.0 * f - 2.0) * g.m2;
    return d2 / ((*p).fin_period * (*p).fin_period);
}

// caudal_fin.rs Transmission::heave_acceleration (linear and recorded)
fn heave_acceleration(phase: f32) -> f32 {
    let p = &params[I];
    if ((*p).transmission_kind == TRANSMISSION_RECORDED) {
        return recorded_second(phase, 1u);
    }
    let omega = TWO_PI * (*p).inputs.freq_hz;
    return (*p).transmission.tail_length_m * (*p).inputs.amp_rad * omega * omega * sin(phase);
}

// caudal_fin.rs Transmission::motion (linear and recorded)
fn fin_motion(phase: f32) -> Motion {
    let p = &params[I];
    if ((*p).transmission_kind == TRANSMISSION_RECORDED) {
        // The phase state is the time since the first sample.
        let th = recorded(phase, 0u);
        let hh = recorded(phase, 1u);
        var r: Motion;
        r.theta_tp = 0.0;
        r.h = hh.x;
        r.h_dot = hh.y;
        r.theta = th.x;
        return r;
    }
    let s = sin(phase);
    let c = cos(phase);
    let freq = (*p).inputs.freq_hz;
    let amp = (*p).inputs.amp_rad;
    let bias = (*p).inputs.bias_rad;
    let lt = (*p).transmission.tail_length_m;
    let omega = TWO_PI * freq;
    let theta_tp = amp * s + bias;
    var m: Motion;
    m.theta_tp = theta_tp;
    m.h = -lt * theta_tp;
    m.h_dot = -lt * amp * omega * c;
    m.theta = -(*p).transmission.pitch_heave_ratio * amp * (s * (*p).transmission.pitch_phase_cos + c * (*p).transmission.pitch_phase_sin)
        + (*p).transmission.pitch_bias_gain * bias;
    return m;
}

// caudal_fin.rs CaudalFin::load
// with the lift at the effective angle WAGNER_INSTANT·alpha + lagged under unsteady_lift
// (CaudalFin::load_at, Unsteady::effective), and the potential lift's slope scaled by
// lift_stall's factor 1 − (1 − r)·separated (effects/fin.rs Stall::factor)
fn caudal_load(u: f32, v: f32, r: f32, m: Motion, lagged: f32, separated: f32) -> FinLoad {
    let p = &params[I];
    let x_m = (*p).caudal.x_m;
    var out: FinLoad;
    var vx = u - r * m.h;
    if ((effect_flags() & EFFECT_FIN_ARC) != 0u) {
        // effects/fin.rs FinArc::x_dot: the centre's surge along its arc
        let r2 = (*p).effects.fin_arc_radius * (*p).effects.fin_arc_radius;
        vx += m.h * m.h_dot / sqrt(max(r2 - m.h * m.h, r2 * 1e-6));
    }
    let vy = v + r * x_m + m.h_dot;
    let v2 = vx * vx + vy * vy;
    if (v2 < 1e-24) {
        return out;
    }
    let speed = sqrt(v2);
    let ex = vx / speed;
    let ey = vy / speed;
    let beta = atan2(vy, vx);
    var alpha = m.theta - beta;
    if (alpha > PI) {
        alpha -= TWO_PI;
    } else if (alpha < -PI) {
        alpha += TWO_PI;
    }
    var al = alpha;
    if ((effect_flags() & EFFECT_UNSTEADY) != 0u) {
        al = WAGNER_INSTANT * alpha + lagged;
    }
    let pi_ar_e = PI * (*p).caudal.aspect_ratio * (*p).caudal.oswald;
    var a = (*p).caudal.lift_slope;
    if ((effect_flags() & EFFECT_STALL) != 0u) {
        a *= 1.0 - (*p).effects.stall_loss * separated;
    }
    var cl: f32;
    var cd: f32;
    if ((effect_flags() & EFFECT_LARGE_ANGLE) != 0u) {
        // caudal_fin.rs FinLaw::LargeAngle ([caudal_fin.large_angle]): the potential
        // lift at the effective angle, the vortex term at the instantaneous one
        let sa = sin(alpha);
        let ca = cos(alpha);
        var sp = sa;
        var cp = ca;
        if ((effect_flags() & EFFECT_UNSTEADY) != 0u) {
            sp = sin(al);
            cp = cos(al);
        }
        let cl_p = a * sp * cp;
        let cn_v = (*p).effects.large_angle_k_v * sa * abs(sa);
        cl = cl_p + cn_v * ca;
        cd = (*p).caudal.cd0 + cl_p * cl_p / pi_ar_e + cn_v * sa;
    } else {
        cl = a * al;
        cd = (*p).caudal.cd0 + cl * cl / pi_ar_e;
    }
    let q = (*p).caudal.half_rho_s * v2;
    out.fx = q * (-cl * ey - cd * ex);
    out.fy = q * (cl * ex - cd * ey);
    out.n = x_m * out.fy - m.h * out.fx;
    out.alpha = alpha;
    out.speed = speed;
    return out;
}

// effects/current.rs and swimmer.rs loads: the body's velocity relative to the water,
// ν − ᵇR_i·V (ν itself without a current)
// frames.rs body_from_inertial, its first two columns: the tank's i x and i y axes in Σb
// (eq. 3.6), for the terms that act along the tank (the current, the tether)
fn inertial_axes_in_body(s: array<f32, STATE_LEN>) -> array<vec3<f32>, 2> {
    let sf = sin(s[3]);
    let cf = cos(s[3]);
    let st = sin(s[4]);
    let ct = cos(s[4]);
    let sp = sin(s[5]);
    let cp = cos(s[5]);
    return array<vec3<f32>, 2>(
        vec3<f32>(cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * st * cf),
        vec3<f32>(sp * ct, cp * cf + sp * st * sf, -cp * sf + sp * st * cf),
    );
}

fn relative_velocity(s: array<f32, STATE_LEN>) -> vec3<f32> {
    let e = &params[I].effects;
    let v = vec3<f32>(s[6], s[7], s[8]);
    if ((effect_flags() & EFFECT_CURRENT) == 0u) {
        return v;
    }
    let a = inertial_axes_in_body(s);
    return v - (a[0] * (*e).current_x + a[1] * (*e).current_y);
}

// effects/mod.rs Effects::load: the catalog's additive terms, [X, Y, Z, K, M, N], at the
// velocity relative to the water vr (the tether at the ground velocity in s)
fn effects_load(s: array<f32, STATE_LEN>, vr: vec3<f32>, m: Motion) -> array<f32, 6> {
    let e = &params[I].effects;
    let h_dot = m.h_dot;
    let u = vr.x;
    let v = vr.y;
    let r = s[11];
    var out: array<f32, 6>;
    // effects/skin_friction.rs SkinFriction::load
    if ((effect_flags() & EFFECT_SKIN_FRICTION) != 0u) {
        let au = abs(u);
        let re = au * (*e).skin_l_over_nu;
        var f = 0.0;
        if (re < (*e).skin_re_tr) {
            f = 1.328 * u * sqrt(au) / sqrt((*e).skin_l_over_nu);
        } else {
            f = u * au * (0.074 * pow(re, -0.2) - (*e).skin_a / re);
        }
        out[0] -= (*e).skin_k * f;
    }
    // effects/wave_drag.rs WaveDrag::load
    if ((effect_flags() & EFFECT_WAVE) != 0u) {
        let u2 = u * u;
        if (u2 >= 1e-12) {
            out[0] -= (*e).wave_k * u * abs(u) * exp(-(*e).wave_two_g_h / u2);
        }
    }
    // effects/tail.rs TailInertia::load and ReactiveThrust::load
    if ((effect_flags() & (EFFECT_TAIL_INERTIA | EFFECT_REACTIVE)) != 0u) {
        let hdd = heave_acceleration(s[12]);
        let xp = params[I].caudal.pivot_x_m;
        let xt = params[I].caudal.x_m;
        let lt = xp - xt;
        if ((effect_flags() & EFFECT_TAIL_INERTIA) != 0u) {
            let mt = (*e).tail_mass;
            // The fin's plate recoils normal to its chord, at its centre (x_T, h).
            let f = (*e).tail_fin_mass * hdd * cos(m.theta);
            let fx = f * sin(m.theta);
            let fy = -f * cos(m.theta);
            out[0] += fx;
            out[1] += fy - 0.5 * mt * hdd;
            out[5] += xt * fy - m.h * fx - mt * hdd * (0.5 * xp - lt / 3.0);
        }
        if ((effect_flags() & EFFECT_REACTIVE) != 0u) {
            let ma = (*e).reactive_ma;
            let lateral = v + xt * r + h_dot;
            let w = lateral + u * m.h / lt;
            out[0] += ma * (w * lateral - 0.5 * w * w);
            let y = -u * ma * w;
            out[1] += y;
            out[5] += xt * y;
        }
    }
    // effects/tether.rs Tether::load, with the first two columns of ᵇR_i (eq. 3.6): the
    // cable from the attachment to the dolly at (anchor, y_att − τ_d·ẏ_att), its damper along it
    if ((effect_flags() & EFFECT_TETHER) != 0u) {
        let ax = inertial_axes_in_body(s);
        let ix = ax[0];
        let iy = ax[1];
        let xa = (*e).tether_attach;
        let vy = s[7] + r * xa;
        let vz = s[8] - s[10] * xa;
        let dx = s[0] + ix.x * xa - (*e).tether_anchor;
        let ddx = ix.x * s[6] + ix.y * vy + ix.z * vz;
        let dy = (*e).tether_lag * (iy.x * s[6] + iy.y * vy + iy.z * vz);
        let d2 = dx * dx + dy * dy;
        var along = 0.0;
        if (d2 >= 1e-12) {
            along = (*e).tether_c * dx * ddx / d2;
        }
        let fx = -((*e).tether_k + along) * dx;
        let fy = -((*e).tether_k + along) * dy;
        let fb = ix * fx + iy * fy;
        out[0] += fb.x;
        out[1] += fb.y;
        out[2] += fb.z;
        out[4] -= xa * fb.z;
        out[5] += xa * fb.y;
    }
    // effects/sideslip.rs SideslipLift::load
    if ((effect_flags() & EFFECT_SIDESLIP) != 0u) {
        let y = -(*e).side_k * sqrt(u * u + v * v) * v;
        out[1] += y;
        out[5] += (*e).side_x_cp * y;
    }
    // effects/peduncle.rs PeduncleDrag::load
    if ((effect_flags() & EFFECT_PEDUNCLE) != 0u) {
        // The straight tail's inclination φ = −atan(h/L_t), L_t = the stations' span.
        let lt = f32(PEDUNCLE_STATIONS) * (*e).ped_dx;
        let inv = 1.0 / sqrt(lt * lt + m.h * m.h);
        let sp = -m.h * inv;
        let cp = lt * inv;
        for (var i = 0u; i < PEDUNCLE_STATIONS; i++) {
            let x = (*e).ped_x0 - f32(i) * (*e).ped_dx;
            let s = (f32(i) + 0.5) / f32(PEDUNCLE_STATIONS);
            let y = s * m.h;
            let w = v + x * r + s * h_dot;
            let wn = w * cp - (u - r * y) * sp;
            let f = (*e).ped_k * abs(wn) * wn;
            let fx = f * sp;
            let fy = -(f * cp);
            out[0] += fx;
            out[1] += fy;
            out[5] += x * fy - y * fx;
        }
    }
    return out;
}

// pectoral_fin.rs PectoralFins::load
fn pectoral_load(v: vec3<f32>, w: vec3<f32>) -> array<f32, 6> {
    let p = &params[I];
    var out: array<f32, 6>;
    let x_m = (*p).pectoral.x_m;
    let y_m = (*p).pectoral.y_m;
    let collective = (*p).inputs.collective_rad;
    let differential = (*p).inputs.differential_rad;
    for (var side = 0u; side < 2u; side++) {
        var y_k = y_m;
        var delta = collective + differential;
        if (side == 1u) {
            y_k = -y_m;
            delta = collective - differential;
        }
        let uk = v.x - w.z * y_k;
        let wk = v.z + w.x * y_k - w.y * x_m;
        let v2 = uk * uk + wk * wk;
        if (v2 < 1e-24) {
            continue;
        }
        let af = atan2(wk, uk);
        let alpha = delta + af;
        let cl = (*p).pectoral.lift_slope * alpha;
        // The CPU step takes |sin α| from the angle-sum identity with sin δ, cos δ once a step
        // (PectoralFins::load_pitched); the same value, here from the GPU's own sin.
        let cd = (*p).pectoral.cd0 + (*p).pectoral.plate_cd * abs(sin(alpha))
            + cl * cl / (PI * (*p).pectoral.aspect_ratio * (*p).pectoral.oswald);
        let q = (*p).pectoral.half_rho_s_each * v2;
        let inv = 1.0 / sqrt(v2);
        let s = wk * inv;
        let c = uk * inv;
        let fx = q * (cl * s - cd * c);
        let fz = q * (-cl * c - cd * s);
        out[0] += fx;
        out[2] += fz;
        out[3] += y_k * fz;
        out[4] -= x_m * fz;
        out[5] -= y_k * fx;
    }
    return out;
}

// drag.rs BodyDrag::load_planar
fn drag_planar(u: f32, v: f32, r: f32) -> vec3<f32> {
    let p = &params[I];
    var y = 0.0;
    var n = 0.0;
    for (var j = 0u; j < N_STATIONS; j++) {
        let x = (*p).drag_x[j];
        let vl = v + r * x;
        let f = -(*p).k_lateral[j] * abs(vl) * vl;
        y += f;
        n += f * x;
    }
    return vec3<f32>(-(*p).k_axial * abs(u) * u, y, n);
}

// drag.rs BodyDrag::load (heave and pitch part; surge, sway, yaw from drag_planar)
fn drag_vertical(w_heave: f32, q: f32) -> vec2<f32> {
    let p = &params[I];
    var z = 0.0;
    var m = 0.0;
    for (var j = 0u; j < N_STATIONS; j++) {
        let x = (*p).drag_x[j];
        let wl = w_heave - q * x;
        let f = -(*p).k_vertical[j] * abs(wl) * wl;
        z += f;
        m -= f * x;
    }
    return vec2<f32>(z, m);
}

// rigid_body.rs MassProperties::coriolis
fn coriolis(v: vec3<f32>, w: vec3<f32>) -> array<f32, 6> {
    let p = &params[I];
    let m = (*p).mass;
    let rg = vec3<f32>((*p).com[0], (*p).com[1], (*p).com[2]);
    let wv = cross3(w, v);
    let wwr = cross3(w, cross3(w, rg));
    let iw = vec3<f32>(
        (*p).inertia[0] * w.x + (*p).inertia[1] * w.y + (*p).inertia[2] * w.z,
        (*p).inertia[3] * w.x + (*p).inertia[4] * w.y + (*p).inertia[5] * w.z,
        (*p).inertia[6] * w.x + (*p).inertia[7] * w.y + (*p).inertia[8] * w.z,
    );
    let wiw = cross3(w, iw);
    let rwv = cross3(rg, wv);
    return array<f32, 6>(
        m * (wv.x + wwr.x), m * (wv.y + wwr.y), m * (wv.z + wwr.z),
        wiw.x + m * rwv.x, wiw.y + m * rwv.y, wiw.z + m * rwv.z,
    );
}

// added_mass.rs AddedMass::kirchhoff
fn kirchhoff(v: vec3<f32>, w: vec3<f32>) -> array<f32, 6> {
    let p = &params[I];
    let nu = array<f32, 6>(v.x, v.y, v.z, w.x, w.y, w.z);
    var mom: array<f32, 6>;
    for (var i = 0u; i < 6u; i++) {
        var acc = 0.0;
        for (var j = 0u; j < 6u; j++) {
            acc += (*p).m_a[i * 6u + j] * nu[j];
        }
        mom[i] = acc;
    }
    let p1 = vec3<f32>(mom[0], mom[1], mom[2]);
    let p2 = vec3<f32>(mom[3], mom[4], mom[5]);
    let f = cross3(w, p1);
    let m1 = cross3(w, p2);
    let m2 = cross3(v, p1);
    return array<f32, 6>(-f.x, -f.y, -f.z, -m1.x - m2.x, -m1.y - m2.y, -m1.z - m2.z);
}

// swimmer.rs Swimmer::derivative_and_loads
fn derivative(s: array<f32, STATE_LEN>, planar: bool) -> Deriv {
    let p = &params[I];
    var out: Deriv;
    let v = vec3<f32>(s[6], s[7], s[8]);
    let w = vec3<f32>(s[9], s[10], s[11]);
    // body_from_inertial (frames.rs), needed by hydrostatics and the kinematics in 6-DOF
    let sf = sin(s[3]);
    let cf = cos(s[3]);
    let st = sin(s[4]);
    let ct = cos(s[4]);
    let sp = sin(s[5]);
    let cp = cos(s[5]);
    // The fluid's loads see the velocity relative to the water (effects/current.rs)
    let vr = relative_velocity(s);
    let motion = fin_motion(s[12]);
    let fin = caudal_load(vr.x, vr.y, w.z, motion, s[13], s[14]);
    out.fin = fin;
    // caudal_fin.rs Unsteady::rate
    var al = fin.alpha;
    if ((effect_flags() & EFFECT_UNSTEADY) != 0u) {
        out.d[13] = ((1.0 - WAGNER_INSTANT) * fin.alpha - s[13]) * fin.speed * (*p).effects.unsteady_two_over_kc;
        al = WAGNER_INSTANT * fin.alpha + s[13];
    }
    // effects/fin.rs Stall::rate, at the angle the potential lift sees (caudal_fin.rs
    // CaudalFin::load_at, which returns it as FinLoad::separation_rate)
    if ((effect_flags() & EFFECT_STALL) != 0u) {
        let sigma = 1.0 / (1.0 + exp(-STALL_SHARPNESS * (abs(al) - (*p).effects.stall_centre)));
        out.d[14] = (sigma - s[14]) * fin.speed * (*p).effects.stall_two_over_tc;
    }
    out.h_dot = motion.h_dot;
    out.d[12] = TWO_PI * (*p).inputs.freq_hz;
    var total: array<f32, 6>;
    let dp = drag_planar(vr.x, vr.y, w.z);
    total[0] = dp.x;
    total[1] = dp.y;
    total[5] = dp.z;
    if (!planar) {
        let dv = drag_vertical(vr.z, w.y);
        total[2] = dv.x;
        total[4] = dv.y;
        // hydrostatics.rs: gravity's direction in Σb is the third column of ᵇR_i
        let down = vec3<f32>(-st, sf * ct, cf * ct);
        let fw = down * (*p).weight;
        let fb = -down * (*p).buoyancy;
        let mw = cross3(vec3<f32>((*p).com[0], (*p).com[1], (*p).com[2]), fw);
        let mb = cross3(vec3<f32>((*p).cob[0], (*p).cob[1], (*p).cob[2]), fb);
        total[0] += fw.x + fb.x;
        total[1] += fw.y + fb.y;
        total[2] += fw.z + fb.z;
        total[3] += mw.x + mb.x;
        total[4] += mw.y + mb.y;
        total[5] += mw.z + mb.z;
    }
    total[0] += fin.fx;
    total[1] += fin.fy;
    total[5] += fin.n;
    if ((*p).has_pectoral != 0u) {
        let l = pectoral_load(vr, w);
        for (var k = 0u; k < 6u; k++) {
            total[k] += l[k];
        }
    }
    if (effect_flags() & ~(EFFECT_STALL | EFFECT_CURRENT)) != 0u {
        let el = effects_load(s, vr, motion);
        for (var k = 0u; k < 6u; k++) {
            total[k] += el[k];
        }
    }
    if ((effect_flags() & EFFECT_CURRENT) != 0u) {
        // −M_A·(ω × ᵇR_i·V, 0)
        let t = cross3(w, v - vr);
        for (var j = 0u; j < 6u; j++) {
            total[j] -= (*p).m_a[j * 6u] * t.x + (*p).m_a[j * 6u + 1u] * t.y + (*p).m_a[j * 6u + 2u] * t.z;
        }
    }
    let c = coriolis(v, w);
    let kc = kirchhoff(vr, w);
    for (var j = 0u; j < 6u; j++) {
        total[j] += kc[j] - c[j];
    }
    if (planar) {
        let f = vec3<f32>(total[0], total[1], total[5]);
        let rows = array<u32, 3>(0u, 1u, 5u);
        for (var i = 0u; i < 3u; i++) {
            out.d[6u + rows[i]] = (*p).m_inv_planar[i * 3u] * f.x + (*p).m_inv_planar[i * 3u + 1u] * f.y
                + (*p).m_inv_planar[i * 3u + 2u] * f.z;
        }
        out.d[0] = v.x * cp - v.y * sp;
        out.d[1] = v.x * sp + v.y * cp;
        out.d[5] = w.z;
    } else {
        for (var i = 0u; i < 6u; i++) {
            var a = 0.0;
            for (var j = 0u; j < 6u; j++) {
                a += (*p).m_inv[i * 6u + j] * total[j];
            }
            out.d[6u + i] = a;
        }
        // ⁱṙ = ᵇR_iᵀ v with the rows of eq. 3.6
        let r0 = vec3<f32>(cp * ct, sp * ct, -st);
        let r1 = vec3<f32>(-sp * cf + cp * st * sf, cp * cf + sp * st * sf, sf * ct);
        let r2 = vec3<f32>(sp * sf + cp * st * cf, -cp * sf + sp * st * cf, cf * ct);
        let pos = r0 * v.x + r1 * v.y + r2 * v.z;
        out.d[0] = pos.x;
        out.d[1] = pos.y;
        out.d[2] = pos.z;
        // frames.rs euler_rates
        if (abs(s[4]) > PITCH_LIMIT) {
            out.ok = 1u;
        }
        let a = w.y * sf + w.z * cf;
        out.d[3] = w.x + a * st / ct;
        out.d[4] = w.y * cf - w.z * sf;
        out.d[5] = a / ct;
    }
    return out;
}

fn axpy(s: array<f32, STATE_LEN>, h: f32, k: array<f32, STATE_LEN>) -> array<f32, STATE_LEN> {
    var o = s;
    for (var i = 0u; i < STATE_ACTIVE; i++) {
        o[i] = s[i] + h * k[i];
    }
    return o;
}

fn tail_phase(step: u32) -> f32 {
    let p = &params[I];
    if ((*p).transmission_kind == TRANSMISSION_RECORDED) {
        // Recorded fin: the phase is the time, not wrapped.
        return (*p).phase0 + run.dt * f32(step);
    }
    return (*p).phase0 + TWO_PI * fract((*p).cycles_per_step * f32(step));
}

fn finite(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7f800000u) != 0x7f800000u;
}

fn kahan_add(a: KahanSum, x: f32) -> KahanSum {
    let y = x - a.comp;
    let t = a.sum + y;
    var o: KahanSum;
    o.comp = (t - a.sum) - y;
    o.sum = t;
    return o;
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= arrayLength(&params) || i >= run.n) {
        return;
    }
    I = i;
    var acc = accs[i];
    if (acc.diverged_at != 0u) {
        return;
    }
    let p = &params[i];
    var s: array<f32, STATE_LEN>;
    for (var k = 0u; k < STATE_LEN; k++) {
        s[k] = states[i].s[k];
    }
    s[12] = tail_phase(run.k0);
    let planar = run.planar != 0u;
    let dt = run.dt;
    let h6 = dt / 6.0;
    for (var step = run.k0; step < run.k1; step++) {
        // swimmer.rs step_rk4_with_loads
        let k1 = derivative(s, planar);
        let k2 = derivative(axpy(s, 0.5 * dt, k1.d), planar);
        let k3 = derivative(axpy(s, 0.5 * dt, k2.d), planar);
        let k4 = derivative(axpy(s, dt, k3.d), planar);
        if ((k1.ok | k2.ok | k3.ok | k4.ok) != 0u) {
            acc.diverged_at = step + 1u;
            acc.diverged_kind = DIVERGED_GIMBAL_LOCK;
            break;
        }
        var next = s;
        var ok = true;
        for (var j = 0u; j < STATE_ACTIVE; j++) {
            next[j] = s[j] + h6 * (k1.d[j] + 2.0 * (k2.d[j] + k3.d[j]) + k4.d[j]);
            ok = ok && finite(next[j]);
        }
        if (!ok) {
            acc.diverged_at = step + 1u;
            acc.diverged_kind = DIVERGED_NON_FINITE;
            break;
        }
        // metrics.rs Accumulator::observe, at the step's start state and first-stage loads
        let u = s[6];
        if (step % (*p).sample_every == 0u) {
            let slot = step / (*p).sample_every;
            if (slot < run.n_samples) {
                samples[i * run.n_samples + slot] = u;
            }
        }
        if (step >= (*p).window_start) {
            acc.sums.u = kahan_add(acc.sums.u, u);
            acc.sums.speed = kahan_add(acc.sums.speed, sqrt(u * u + s[7] * s[7]));
            acc.sums.r = kahan_add(acc.sums.r, s[11]);
            acc.sums.thrust_power = kahan_add(acc.sums.thrust_power, k1.fin.fx * u);
            acc.sums.fin_power = kahan_add(acc.sums.fin_power, -k1.fin.fy * k1.h_dot);
            acc.max_alpha = max(acc.max_alpha, abs(k1.fin.alpha));
            acc.max_hinge_moment = max(acc.max_hinge_moment,
                abs(k1.fin.n - (*p).caudal.pivot_x_m * k1.fin.fy));
        } else if (step >= (*p).prev_start) {
            acc.sums.u_prev = kahan_add(acc.sums.u_prev, u);
        }
        next[12] = tail_phase(step + 1u);
        s = next;
        // metrics.rs Accumulator::track: compare with the reference at frame boundaries
        if ((*p).ref_len > 0u && (step + 1u) % (*p).ref_steps_per_frame == 0u) {
            let f = (step + 1u) / (*p).ref_steps_per_frame;
            if (f < (*p).ref_len) {
                let base = ((*p).ref_offset + f) * 3u;
                let chans = array<u32, 3>(6u, 7u, 11u);
                for (var c = 0u; c < 3u; c++) {
                    let m = reference[base + c];
                    if (finite(m)) {
                        let e = s[chans[c]] - m;
                        residuals[base + c] = e;
                        if (c == 0u) {
                            acc.sums.track_u = kahan_add(acc.sums.track_u, e * e);
                        } else if (c == 1u) {
                            acc.sums.track_v = kahan_add(acc.sums.track_v, e * e);
                        } else {
                            acc.sums.track_r = kahan_add(acc.sums.track_r, e * e);
                        }
                        acc.tracked[c] += 1u;
                    }
                }
            }
        }
    }
    for (var k = 0u; k < STATE_LEN; k++) {
        states[i].s[k] = s[k];
    }
    accs[i] = acc;
}
