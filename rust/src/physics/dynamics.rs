//! Floating-base rigid-body dynamics of the 22-DoF quadruped (thesis §3.2, eq. 3.16).
//!
//! Eq. 3.16 writes the Newton–Euler model as `H(q) [v̇_B; ω̇_B; θ̈] + b(q, v) + u_E = [0; 0; τ]`.
//! quadgait solves it for the accelerations with Featherstone's articulated-body algorithm
//! ([`aba_from_kinematics`], O(n), *Rigid Body Dynamics Algorithms* §7.3, with the
//! floating-base form of §9.2), loops running over the `parent` array in tree order. The recursive
//! Newton–Euler algorithm ([`rnea`]) and the mass matrix built from it ([`mass_matrix`]) are
//! kept for checks: `H⁻¹(τ − b)` must equal the ABA result.
//!
//! Base velocity and acceleration are body-frame coordinates: the base twist `(ω_B, v_B)` in
//! the base frame, and its time derivative, which for body coordinates is the spatial
//! acceleration in the base frame. Uniform gravity does not change joint accelerations of a
//! free-floating tree, it only adds `R_Bᵀ g` to the base's linear spatial acceleration; the ABA
//! is therefore run without gravity and gravity added to the base acceleration at the end.

use nalgebra::{DMatrix, DVector};

use crate::error::Error;
use crate::physics::coefficients::Coefficients;
use crate::physics::model::{Model, N_BODIES, N_DOF, N_JOINTS};
use crate::physics::real::Real;
use crate::physics::spatial::{
    AxisRotation, Force, JointPlacement, Mat3, Motion, OffsetKind, Placement, SpatialInertia, Vec3,
};
use crate::physics::state::{Data, State};

/// Gravitational acceleration in world coordinates, m/s².
#[inline]
pub fn gravity_world(model: &Model) -> Vec3 {
    Vec3::new(0.0, 0.0, -model.params.integrator.gravity)
}

/// The configuration and velocity the kinematics needs, at scalar type `T` (one environment,
/// or one per lane): the base placement `world_R_base` and position (m, world), the base twist
/// `(ω_B, v_B)` (rad/s, m/s, base frame), and the joint angles (rad) and rates (rad/s).
#[derive(Clone, Copy, Debug)]
pub struct Configuration<T: Real = f64> {
    /// `world_R_base` and the base origin in the world, m.
    pub base: Placement<T>,
    /// Base twist in base coordinates.
    pub base_twist: Motion<T>,
    /// Joint angles, rad (simulator joint order).
    pub q: [T; N_JOINTS],
    /// Joint rates, rad/s.
    pub qd: [T; N_JOINTS],
}

impl Configuration {
    /// The configuration of `state`.
    #[inline]
    pub fn of(state: &State) -> Configuration {
        Configuration {
            base: Placement {
                rot: *state.base_orientation.to_rotation_matrix().matrix(),
                trans: state.base_position,
            },
            base_twist: state.base_twist(),
            q: state.joint_positions,
            qd: state.joint_velocities,
        }
    }
}

/// Motion subspace (joint twist per unit rate) of a revolute joint about `axis` (its child
/// frame), times `rate`.
#[inline(always)]
fn joint_motion<T: Real>(axis: usize, rate: T) -> Motion<T> {
    let mut m = Motion::ZERO;
    m.ang[axis] = rate;
    m
}

/// First ABA pass: body placements (parent and world), body twists and the velocity-product
/// accelerations `c_i`. Also resets the external forces to zero.
pub fn forward_kinematics(model: &Model, state: &State, data: &mut Data) {
    forward_kinematics_at(model, &Configuration::of(state), data);
}

/// [`forward_kinematics`] of a [`Configuration`], at any scalar type.
#[inline(always)]
pub fn forward_kinematics_at<T: Real, M: Coefficients<T>>(
    coefficients: &M,
    config: &Configuration<T>,
    data: &mut Data<T>,
) {
    let model = coefficients.structure();
    data.world_placement[0] = config.base;
    data.velocity[0] = config.base_twist;
    data.bias_acceleration[0] = Motion::ZERO;
    data.external_force[0] = Force::ZERO;
    for i in 1..N_BODIES {
        let j = i - 1;
        let p = model.parent[i];
        let body = body_kinematics(
            model.joint_axis[j],
            coefficients.joint_origin(j),
            model.joint_offset_kind[j],
            config.q[j],
            config.qd[j],
            &data.world_placement[p],
            &data.velocity[p],
        );
        data.joint_placement[i] = body.joint;
        data.world_placement[i] = body.world;
        data.velocity[i] = body.velocity;
        data.bias_acceleration[i] = body.bias_acceleration;
        data.external_force[i] = Force::ZERO;
    }
}

/// One body's kinematics across its joint (the first ABA pass for one body).
#[derive(Clone, Copy, Debug)]
pub struct BodyKinematics<T: Real> {
    /// Placement of the body in its parent.
    pub joint: JointPlacement<T>,
    /// Placement of the body in the world.
    pub world: Placement<T>,
    /// Twist of the body, body coordinates.
    pub velocity: Motion<T>,
    /// Velocity-product acceleration `c = v × S q̇`, body coordinates.
    pub bias_acceleration: Motion<T>,
}

/// The kinematics of a body on a revolute joint about `axis` (its child frame) at `origin`
/// (m, parent frame; shape `kind`), angle `q` (rad) and rate `qd` (rad/s), from its parent's
/// world placement and twist (parent coordinates). The one code of every layout: the scalar
/// step and the lanes (environments or legs) call it per body.
#[inline(always)]
pub fn body_kinematics<T: Real>(
    axis: usize,
    origin: Vec3<T>,
    kind: OffsetKind,
    q: T,
    qd: T,
    parent: &Placement<T>,
    parent_velocity: &Motion<T>,
) -> BodyKinematics<T> {
    let x = JointPlacement {
        rot: AxisRotation::new(axis, q),
        trans: origin,
        kind,
    };
    let world = Placement {
        rot: x.rot.right_multiply(&parent.rot),
        trans: parent.trans + parent.rot * x.trans,
    };
    let vj = joint_motion(axis, qd);
    let v = x.inv_act_motion(parent_velocity) + vj;
    BodyKinematics {
        joint: x,
        world,
        velocity: v,
        bias_acceleration: v.cross_motion(&vj),
    }
}

/// Second and third ABA passes. Needs [`forward_kinematics`] and the external forces in
/// `data.external_force`. `tau` are the joint torques (N·m). Writes `data.base_acceleration`
/// (including gravity), `data.joint_acceleration` and `data.acceleration`.
///
/// Fails with [`Error::Diverged`] when the base's articulated inertia is not positive
/// definite (only possible for a non-finite state).
pub fn aba_from_kinematics(
    model: &Model,
    data: &mut Data,
    tau: &[f64; N_JOINTS],
    time: f64,
) -> Result<(), Error> {
    if aba_at(model, data, tau) {
        Ok(())
    } else {
        Err(Error::Diverged { time })
    }
}

/// [`aba_from_kinematics`] at any scalar type; returns, per lane, whether the base's
/// articulated inertia was positive definite (where not, that lane's accelerations are
/// meaningless).
#[inline(always)]
pub fn aba_at<T: Real, M: Coefficients<T>>(
    coefficients: &M,
    data: &mut Data<T>,
    tau: &[T; N_JOINTS],
) -> T::Mask {
    let model = coefficients.structure();
    // `I^A_i` starts as the rigid inertia and `p^A_i` as the rigid bias force
    // `v ×* I v − f_ext`, and both gather their children's contributions: the first child to
    // reach a body writes `start + (its part)`, later ones add theirs, and a body no child
    // reached (a foot) starts where it is processed — the same sums in the same order as
    // starting every body first, without copying 17 rigid inertias. The inertia is gathered
    // in the slot of the body's tree depth: the bodies are numbered depth first
    // ([`Model::parent`]), so two bodies of one depth never gather at once, and the pass
    // streams through 5 inertias instead of 17 (216 B each; 864 B in 4 lanes).
    let mut slot = [0usize; N_BODIES];
    for i in 1..N_BODIES {
        slot[i] = slot[model.parent[i]] + 1;
    }
    let mut gathered = [false; N_BODIES];
    for i in (1..N_BODIES).rev() {
        let j = i - 1;
        if !gathered[i] {
            data.bias_force[i] = rigid_bias(
                coefficients.inertia(i),
                &data.velocity[i],
                &data.external_force[i],
            );
        }
        let ia = if gathered[i] {
            &data.articulated_inertia[slot[i]]
        } else {
            coefficients.inertia(i)
        };
        let x = &data.joint_placement[i];
        let body = articulate(
            model.joint_axis[j],
            ia,
            &data.bias_force[i],
            tau[j],
            &data.bias_acceleration[i],
            x,
        );
        data.u_column[i] = body.u_column;
        data.d[i] = body.d;
        data.u[i] = body.u;
        let p = model.parent[i];
        let so_far = if gathered[p] {
            &data.articulated_inertia[slot[p]]
        } else {
            coefficients.inertia(p)
        };
        data.articulated_inertia[slot[p]] = sum(so_far, &body.inertia_in_parent);
        if gathered[p] {
            data.bias_force[p] += body.bias_in_parent;
        } else {
            data.bias_force[p] = rigid_bias(
                coefficients.inertia(p),
                &data.velocity[p],
                &data.external_force[p],
            ) + body.bias_in_parent;
        }
        gathered[p] = true;
    }
    let (a0, ok) = solve_base(&data.articulated_inertia[0], &data.bias_force[0]);
    data.acceleration[0] = a0;
    for i in 1..N_BODIES {
        let j = i - 1;
        let (a, qdd) = body_acceleration(
            model.joint_axis[j],
            &data.joint_placement[i],
            &data.acceleration[model.parent[i]],
            &data.bias_acceleration[i],
            &data.u_column[i],
            data.u[i],
            data.d[i],
        );
        data.acceleration[i] = a;
        data.joint_acceleration[j] = qdd;
    }
    data.base_acceleration =
        with_gravity(&a0, &data.world_placement[0].rot, coefficients.gravity());
    ok
}

/// One body of the ABA's backward pass (Featherstone §7.3): its joint's `U`, `D`, `u`, and
/// its articulated inertia and bias force projected across the joint and expressed in the
/// parent frame (what the parent gathers).
#[derive(Clone, Copy, Debug)]
pub struct Articulated<T: Real> {
    /// `U = I^A S`.
    pub u_column: Force<T>,
    /// `D = Sᵀ I^A S`.
    pub d: T,
    /// `u = τ − Sᵀ p^A`.
    pub u: T,
    /// `X* (I^A − U D⁻¹ Uᵀ) X*ᵀ`, parent coordinates.
    pub inertia_in_parent: SpatialInertia<T>,
    /// `X* (p^A + I^a c + U D⁻¹ u)`, parent coordinates.
    pub bias_in_parent: Force<T>,
}

/// The backward-pass step of a body on a revolute joint about `axis`: from its gathered
/// articulated inertia `ia` and bias force `pa` (body coordinates), its joint torque `tau`
/// (N·m), its velocity-product acceleration `c` and its placement `x` in the parent. The one
/// code of every layout (scalar, lanes of environments, lanes of legs).
#[inline(always)]
pub fn articulate<T: Real>(
    axis: usize,
    ia: &SpatialInertia<T>,
    pa: &Force<T>,
    tau: T,
    c: &Motion<T>,
    x: &JointPlacement<T>,
) -> Articulated<T> {
    let k = axis;
    let u_col = Force {
        ang: ia.a.column(k).into_owned(),
        lin: ia.b.row(k).transpose(),
    };
    let d = u_col.ang[k];
    let u = tau - pa.ang[k];
    let inv_d = T::ONE / d;
    let projected = SpatialInertia {
        a: ia.a - u_col.ang * u_col.ang.transpose() * inv_d,
        b: ia.b - u_col.ang * u_col.lin.transpose() * inv_d,
        c: ia.c - u_col.lin * u_col.lin.transpose() * inv_d,
    };
    let mut p = *pa + projected.mul_motion(c);
    p.ang += u_col.ang * (u * inv_d);
    p.lin += u_col.lin * (u * inv_d);
    Articulated {
        u_column: u_col,
        d,
        u,
        inertia_in_parent: x.inertia_to_parent(&projected),
        bias_in_parent: x.act_force(&p),
    }
}

/// The forward-pass step of a body on a revolute joint about `axis`: its spatial acceleration
/// (body coordinates, without gravity) and its joint acceleration (rad/s²), from its
/// placement `x` in the parent, the parent's acceleration, its velocity-product acceleration
/// `c` and its joint's `U`, `u`, `D` ([`articulate`]).
#[inline(always)]
pub fn body_acceleration<T: Real>(
    axis: usize,
    x: &JointPlacement<T>,
    parent: &Motion<T>,
    c: &Motion<T>,
    u_column: &Force<T>,
    u: T,
    d: T,
) -> (Motion<T>, T) {
    let mut a = x.inv_act_motion(parent) + *c;
    let qdd = (u - (u_column.ang.dot(&a.ang) + u_column.lin.dot(&a.lin))) / d;
    a.ang[axis] += qdd;
    (a, qdd)
}

/// The base's acceleration without gravity (base frame) from its articulated inertia and
/// bias force, by [`cholesky_solve`]; and, per lane, whether the inertia was positive
/// definite.
#[inline(always)]
pub fn solve_base<T: Real>(inertia: &SpatialInertia<T>, bias: &Force<T>) -> (Motion<T>, T::Mask) {
    let mut m = [[T::ZERO; 6]; 6];
    for r in 0..3 {
        for c in 0..3 {
            m[r][c] = inertia.a[(r, c)];
            m[r][c + 3] = inertia.b[(r, c)];
            m[r + 3][c] = inertia.b[(c, r)];
            m[r + 3][c + 3] = inertia.c[(r, c)];
        }
    }
    let mut sol = [
        bias.ang.x, bias.ang.y, bias.ang.z, bias.lin.x, bias.lin.y, bias.lin.z,
    ]
    .map(|x| -x);
    let ok = cholesky_solve(&mut m, &mut sol);
    let a0 = Motion {
        ang: Vec3::new(sol[0], sol[1], sol[2]),
        lin: Vec3::new(sol[3], sol[4], sol[5]),
    };
    (a0, ok)
}

/// The base acceleration `a0` (base frame) with uniform gravity `g` (m/s², along world −z)
/// added: `R_Bᵀ g` on its linear part (`world_r_base` = `R_B`).
#[inline(always)]
pub fn with_gravity<T: Real>(a0: &Motion<T>, world_r_base: &Mat3<T>, g: T) -> Motion<T> {
    let g_base = world_r_base.tr_mul(&Vec3::new(T::ZERO, T::ZERO, -g));
    Motion {
        ang: a0.ang,
        lin: a0.lin + g_base,
    }
}

/// `a + b`, block by block (the same sums as `let mut r = *a; r += *b`).
#[inline(always)]
pub fn sum<T: Real>(a: &SpatialInertia<T>, b: &SpatialInertia<T>) -> SpatialInertia<T> {
    SpatialInertia {
        a: a.a + b.a,
        b: a.b + b.b,
        c: a.c + b.c,
    }
}

/// The rigid bias force `v ×* I v − f_ext` of a body of inertia `inertia`, twist `v` and
/// external wrench `f_ext` (body coordinates), where the backward pass starts `p^A`.
#[inline(always)]
pub fn rigid_bias<T: Real>(
    inertia: &SpatialInertia<T>,
    v: &Motion<T>,
    f_ext: &Force<T>,
) -> Force<T> {
    v.cross_force(&inertia.mul_motion(v)) - *f_ext
}

/// Solves `M x = b` for the symmetric 6×6 `m` (row-major; its lower triangle is read and
/// overwritten with the Cholesky factor `L`, `M = L Lᵀ`) in place of `b`; returns, per lane,
/// whether `M` was positive definite. The operations and their order are exactly those of
/// nalgebra's `Cholesky::new` and `solve` (column-wise `axpy` updates, then forward and back
/// substitution), so the `f64` result is bit-identical to nalgebra's.
#[inline(always)]
fn cholesky_solve<T: Real>(m: &mut [[T; 6]; 6], b: &mut [T; 6]) -> T::Mask {
    let mut ok = T::mask_splat(true);
    for j in 0..6 {
        for k in 0..j {
            let factor = -m[j][k];
            for row in m.iter_mut().skip(j) {
                row[j] = factor * row[k] + row[j];
            }
        }
        let diag = m[j][j];
        ok = ok & T::ZERO.lt(diag);
        let denom = diag.sqrt();
        m[j][j] = denom;
        for row in m.iter_mut().skip(j + 1) {
            row[j] /= denom;
        }
    }
    for i in 0..6 {
        let coeff = b[i] / m[i][i];
        b[i] = coeff;
        for k in i + 1..6 {
            b[k] = -coeff * m[k][i] + b[k];
        }
    }
    for i in (0..6).rev() {
        let mut dot = T::ZERO;
        for k in i + 1..6 {
            dot += m[k][i] * b[k];
        }
        b[i] = (b[i] - dot) / m[i][i];
    }
    ok
}

/// Accelerations of the 22 DoF with gravity and no contact, in the layout
/// `[d/dt v_B (base frame, m/s²), d/dt ω_B (base frame, rad/s²), q̈ (rad/s²)]`.
/// `tau` = joint torques (N·m). This is eq. 3.16 solved for the accelerations with u_E = 0.
pub fn forward_dynamics(
    model: &Model,
    state: &State,
    tau: &[f64; N_JOINTS],
    data: &mut Data,
) -> Result<[f64; N_DOF], Error> {
    forward_kinematics(model, state, data);
    aba_from_kinematics(model, data, tau, state.time)?;
    Ok(acceleration_vector(data))
}

/// Packs `data`'s accelerations into the 22-vector layout of [`forward_dynamics`].
pub fn acceleration_vector(data: &Data) -> [f64; N_DOF] {
    let mut out = [0.0; N_DOF];
    out[..3].copy_from_slice(data.base_acceleration.lin.as_slice());
    out[3..6].copy_from_slice(data.base_acceleration.ang.as_slice());
    out[6..].copy_from_slice(&data.joint_acceleration);
    out
}

/// Recursive Newton–Euler inverse dynamics with gravity and no contact: the generalized
/// forces `[base force (base frame, N), base moment (base frame, N·m), joint torques (N·m)]`
/// that produce the accelerations `acc` (layout of [`forward_dynamics`]) in `state`.
/// `with_gravity = false` gives `H acc + C(q, v) v` only.
pub fn rnea(model: &Model, state: &State, acc: &[f64; N_DOF], with_gravity: bool) -> [f64; N_DOF] {
    let mut data = Data::default();
    forward_kinematics(model, state, &mut data);
    let g_base = data.world_placement[0].rot.tr_mul(&gravity_world(model));
    let mut a = [Motion::ZERO; N_BODIES];
    a[0] = Motion {
        ang: Vec3::new(acc[3], acc[4], acc[5]),
        lin: Vec3::new(acc[0], acc[1], acc[2]) - if with_gravity { g_base } else { Vec3::zeros() },
    };
    let mut f = [Force::ZERO; N_BODIES];
    f[0] = model.inertia[0].mul_motion(&a[0])
        + data.velocity[0].cross_force(&model.inertia[0].mul_motion(&data.velocity[0]));
    for i in 1..N_BODIES {
        let j = i - 1;
        a[i] = data.joint_placement[i].inv_act_motion(&a[model.parent[i]])
            + joint_motion(model.joint_axis[j], acc[6 + j])
            + data.bias_acceleration[i];
        let v = data.velocity[i];
        f[i] = model.inertia[i].mul_motion(&a[i]) + v.cross_force(&model.inertia[i].mul_motion(&v));
    }
    let mut out = [0.0; N_DOF];
    for i in (1..N_BODIES).rev() {
        let j = i - 1;
        out[6 + j] = f[i].ang[model.joint_axis[j]];
        let fp = data.joint_placement[i].act_force(&f[i]);
        f[model.parent[i]] += fp;
    }
    out[..3].copy_from_slice(f[0].lin.as_slice());
    out[3..6].copy_from_slice(f[0].ang.as_slice());
    out
}

/// The joint-space inertia matrix H(q) of eq. 3.16 (22×22, layout of [`forward_dynamics`]),
/// built column by column from [`rnea`] with zero velocity and no gravity.
pub fn mass_matrix(model: &Model, state: &State) -> DMatrix<f64> {
    let mut still = *state;
    still.base_linear_velocity = Vec3::zeros();
    still.base_angular_velocity = Vec3::zeros();
    still.joint_velocities = [0.0; N_JOINTS];
    let mut h = DMatrix::zeros(N_DOF, N_DOF);
    for k in 0..N_DOF {
        let mut e = [0.0; N_DOF];
        e[k] = 1.0;
        let col = rnea(model, &still, &e, false);
        h.set_column(k, &DVector::from_row_slice(&col));
    }
    h
}

/// The bias vector b(q, v) of eq. 3.16 (Coriolis, centrifugal and gravity terms).
pub fn bias_vector(model: &Model, state: &State) -> DVector<f64> {
    DVector::from_row_slice(&rnea(model, state, &[0.0; N_DOF], true))
}

/// Kinetic energy, J, from the body twists in `data` (after [`forward_kinematics`]).
pub fn kinetic_energy(model: &Model, data: &Data) -> f64 {
    (0..N_BODIES)
        .map(|i| 0.5 * data.velocity[i].dot(&model.inertia[i].mul_motion(&data.velocity[i])))
        .sum()
}

/// Gravitational potential energy relative to z = 0, J (after [`forward_kinematics`]).
pub fn potential_energy(model: &Model, data: &Data) -> f64 {
    let g = model.params.integrator.gravity;
    (0..N_BODIES)
        .map(|i| model.mass[i] * g * data.world_placement[i].point(&model.com[i]).z)
        .sum()
}

/// Total spatial momentum in world coordinates: `(angular momentum about the world origin,
/// kg·m²/s; linear momentum, kg·m/s)` (after [`forward_kinematics`]).
pub fn world_momentum(model: &Model, data: &Data) -> Force {
    let mut h = Force::ZERO;
    for i in 0..N_BODIES {
        let hi = model.inertia[i].mul_motion(&data.velocity[i]);
        h += data.world_placement[i].act_force(&hi);
    }
    h
}

/// Centre of mass of the whole robot in the world frame, m (after [`forward_kinematics`]).
pub fn center_of_mass(model: &Model, data: &Data) -> Vec3 {
    let mut c = Vec3::zeros();
    for i in 0..N_BODIES {
        c += model.mass[i] * data.world_placement[i].point(&model.com[i]);
    }
    c / model.total_mass
}
