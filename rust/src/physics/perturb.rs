//! Seeded perturbations of the physics (not part of the thesis model; off by default):
//! horizontal pushes on the trunk at random times ([`PushSchedule`], [`Pusher`]) and
//! per-episode randomisation of model parameters within ranges that keep the integrator
//! stable ([`Randomization`]). Every draw comes from a caller-owned ChaCha8 generator, in a
//! fixed order, and a disabled perturbation draws nothing (so its generator stream, and the
//! episode, are unchanged).

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::error::{check_range, Error};
use crate::physics::model::ModelParams;
use crate::physics::spatial::Vec3;
use crate::physics::transcendental::sin_cos;

/// Pushes: a horizontal force of magnitude `force` (N) in a uniformly random direction, at
/// the trunk's centre of mass, for `duration` (s), starting at random times: the gaps between
/// pushes (and before the first) are uniform in `interval` (s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PushSchedule {
    /// Push magnitude, N, in [0, 5000] (0: no pushes). For scale: the robot weighs 981 N.
    pub force: f64,
    /// Push duration, s, in [0.001, 5].
    pub duration: f64,
    /// Range of the gap before each push, s: `0 ≤ interval[0] ≤ interval[1] ≤ 1000`.
    pub interval: [f64; 2],
}

impl PushSchedule {
    /// No pushes.
    pub const OFF: PushSchedule = PushSchedule {
        force: 0.0,
        duration: 0.1,
        interval: [2.0, 2.0],
    };

    /// Checks the ranges in the field docs.
    pub fn validate(&self) -> Result<(), Error> {
        check_range("push_force", self.force, 0.0, 5000.0)?;
        check_range("push_duration", self.duration, 1e-3, 5.0)?;
        check_range("push_interval[0]", self.interval[0], 0.0, 1000.0)?;
        check_range(
            "push_interval[1]",
            self.interval[1],
            self.interval[0],
            1000.0,
        )?;
        Ok(())
    }

    /// Whether it pushes at all.
    pub fn is_on(&self) -> bool {
        self.force > 0.0
    }
}

/// The pushes of one episode: state of a [`PushSchedule`] in time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pusher {
    schedule: PushSchedule,
    start: f64,
    force: Vec3,
}

impl Pusher {
    /// An episode starting at time `t0` (s): draws the first gap (nothing if the schedule is
    /// off).
    pub fn new(schedule: PushSchedule, t0: f64, rng: &mut ChaCha8Rng) -> Pusher {
        let mut p = Pusher {
            schedule,
            start: f64::INFINITY,
            force: Vec3::zeros(),
        };
        if schedule.is_on() {
            p.start = t0 + p.gap(rng);
            p.force = p.direction(rng);
        }
        p
    }

    fn gap(&self, rng: &mut ChaCha8Rng) -> f64 {
        let [lo, hi] = self.schedule.interval;
        if hi > lo {
            rng.random_range(lo..=hi)
        } else {
            lo
        }
    }

    fn direction(&self, rng: &mut ChaCha8Rng) -> Vec3 {
        let phi = rng.random_range(0.0..std::f64::consts::TAU);
        let (sin, cos) = sin_cos(phi);
        Vec3::new(self.schedule.force * cos, self.schedule.force * sin, 0.0)
    }

    /// The push force (world frame, N) acting during the physics step that starts at time
    /// `t` (s); call once per step with non-decreasing `t`. A push covers the steps starting
    /// in `[start, start + duration)`; the next gap and direction are drawn when it ends.
    pub fn force_at(&mut self, t: f64, rng: &mut ChaCha8Rng) -> Vec3 {
        if t < self.start {
            return Vec3::zeros();
        }
        if t < self.start + self.schedule.duration {
            return self.force;
        }
        self.start += self.schedule.duration + self.gap(rng);
        self.force = self.direction(rng);
        self.force_at(t, rng)
    }
}

/// Per-episode ranges of model parameters; each `None` is off (the base value is kept and
/// nothing is drawn). Values are drawn uniformly in this order: trunk mass, friction, servo
/// gain scale, contact stiffness.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Randomization {
    /// Trunk mass range, kg (Table 3.1: 50).
    pub trunk_mass: Option<[f64; 2]>,
    /// Ground friction coefficient B_xy range (eq. 3.18), dimensionless.
    pub friction: Option<[f64; 2]>,
    /// Factor on every servo gain: kp × s, kd × √s (same damping ratio, as the env's
    /// `servo_gain_scale`), dimensionless.
    pub gain_scale: Option<[f64; 2]>,
    /// Contact stiffness K_z range, N/m per point (eq. 3.17).
    pub contact_stiffness: Option<[f64; 2]>,
}

impl Randomization {
    /// Whether anything is randomised.
    pub fn is_on(&self) -> bool {
        self.trunk_mass.is_some()
            || self.friction.is_some()
            || self.gain_scale.is_some()
            || self.contact_stiffness.is_some()
    }

    /// Checks every range (`lo ≤ hi`, finite) and that **every** model drawn from them around
    /// `base` is valid: each parameter's own range and the integrator's stability bounds
    /// ([`crate::physics::stability`]). The bounds are monotone in each randomised parameter
    /// (they grow with K_z and the gains, and with `1/m`: more trunk mass lowers `H⁻¹`), so
    /// checking the 16 corners of the box covers its interior. Each corner's friction must
    /// also satisfy the environment's `friction_epsilon` bound
    /// ([`crate::physics::stability::min_friction_epsilon`], increasing in friction). The
    /// error names the range and the corner's failing parameter with its allowed bound.
    pub fn validate(&self, base: &ModelParams) -> Result<(), Error> {
        if !self.is_on() {
            return Ok(());
        }
        let ranges = [
            ("randomize_trunk_mass", self.trunk_mass),
            ("randomize_friction", self.friction),
            ("randomize_gain_scale", self.gain_scale),
            ("randomize_contact_stiffness", self.contact_stiffness),
        ];
        for (name, r) in ranges {
            if let Some([lo, hi]) = r {
                crate::error::check_finite(name, &[lo, hi])?;
                check_range(&format!("{name}[1]"), hi, lo, f64::MAX)?;
                check_range(&format!("{name}[0]"), lo, 0.0, f64::MAX)?;
            }
        }
        for corner in 0..16u32 {
            let pick = |k: u32, r: Option<[f64; 2]>| {
                r.map(|[lo, hi]| if corner >> k & 1 == 0 { lo } else { hi })
            };
            let p = self.apply(
                base,
                pick(0, self.trunk_mass),
                pick(1, self.friction),
                pick(2, self.gain_scale),
                pick(3, self.contact_stiffness),
            );
            let eps_min = crate::physics::stability::min_friction_epsilon(
                p.contact.friction,
                p.integrator.dt,
            );
            if p.contact.friction_epsilon < eps_min {
                return Err(Error::invalid(
                    "randomize_friction",
                    format!("a corner at friction {}", p.contact.friction),
                    &format!(
                        "friction at most {} with friction_epsilon = {} m/s at dt = {} s (the \
                         environment's bound friction_epsilon >= 0.1 m/s · (friction / 0.8) · \
                         (dt / 1 ms))",
                        0.8 * p.contact.friction_epsilon / 0.1 * (1e-3 / p.integrator.dt),
                        p.contact.friction_epsilon,
                        p.integrator.dt
                    ),
                ));
            }
            p.validate().map_err(|e| {
                Error::invalid(
                    "randomize_* ranges",
                    format!("a corner (trunk mass {} kg, friction {}, gain scale {}, contact stiffness {} N/m) that fails: {e}", p.robot.trunk_mass, p.contact.friction, p.servo.kp[0] / base.servo.kp[0].max(f64::MIN_POSITIVE), p.contact.stiffness),
                    "ranges whose every corner passes ModelParams::validate",
                )
            })?;
        }
        Ok(())
    }

    fn apply(
        &self,
        base: &ModelParams,
        trunk_mass: Option<f64>,
        friction: Option<f64>,
        gain_scale: Option<f64>,
        contact_stiffness: Option<f64>,
    ) -> ModelParams {
        let mut p = *base;
        if let Some(m) = trunk_mass {
            p.robot.trunk_mass = m;
        }
        if let Some(mu) = friction {
            p.contact.friction = mu;
        }
        if let Some(s) = gain_scale {
            p.servo.kp = base.servo.kp.map(|k| k * s);
            p.servo.kd = base.servo.kd.map(|k| k * s.sqrt());
        }
        if let Some(k) = contact_stiffness {
            p.contact.stiffness = k;
        }
        p
    }

    /// Draws one episode's parameters around `base` (call [`Randomization::validate`] once
    /// first; the result then passes [`ModelParams::validate`]).
    pub fn sample(&self, base: &ModelParams, rng: &mut ChaCha8Rng) -> ModelParams {
        let mut draw = |r: Option<[f64; 2]>| {
            r.map(|[lo, hi]| {
                if hi > lo {
                    rng.random_range(lo..=hi)
                } else {
                    lo
                }
            })
        };
        let m = draw(self.trunk_mass);
        let mu = draw(self.friction);
        let s = draw(self.gain_scale);
        let k = draw(self.contact_stiffness);
        self.apply(base, m, mu, s, k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn pushes_last_their_duration_and_come_at_the_drawn_gaps() {
        let schedule = PushSchedule {
            force: 200.0,
            duration: 0.1,
            interval: [0.5, 1.0],
        };
        schedule.validate().unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut pusher = Pusher::new(schedule, 0.0, &mut rng);
        let dt = 1e-3;
        let (mut on, mut pushes, mut last_on) = (0usize, 0usize, false);
        let mut gaps = Vec::new();
        let mut last_end = 0.0;
        for k in 0..20_000 {
            let t = k as f64 * dt;
            let f = pusher.force_at(t, &mut rng);
            let is_on = f != Vec3::zeros();
            if is_on {
                assert!((f.norm() - 200.0).abs() < 1e-9 && f.z == 0.0);
                on += 1;
            }
            if is_on && !last_on {
                pushes += 1;
                gaps.push(t - last_end);
            }
            if !is_on && last_on {
                last_end = t;
            }
            last_on = is_on;
        }
        // Each push covers 100 steps of 1 ms; gaps within [0.5, 1.0] s up to one step.
        assert!((18..=34).contains(&pushes), "{pushes} pushes in 20 s");
        assert!(
            on >= 100 * (pushes - 1) && on <= 100 * pushes + 1,
            "{on} steps on"
        );
        assert!(
            gaps.iter().all(|g| (0.5 - dt..=1.0 + dt).contains(g)),
            "{gaps:?}"
        );
        // Off draws nothing.
        let mut a = ChaCha8Rng::seed_from_u64(1);
        let mut off = Pusher::new(PushSchedule::OFF, 0.0, &mut a);
        assert_eq!(off.force_at(100.0, &mut a), Vec3::zeros());
        assert_eq!(
            a.random::<u64>(),
            ChaCha8Rng::seed_from_u64(1).random::<u64>()
        );
    }

    #[test]
    fn randomised_models_stay_valid_and_unstable_ranges_are_refused() {
        let base = ModelParams::default();
        let r = Randomization {
            trunk_mass: Some([40.0, 60.0]),
            friction: Some([0.5, 0.8]),
            gain_scale: Some([0.8, 1.2]),
            contact_stiffness: Some([5e4, 1.5e5]),
        };
        r.validate(&base).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        for _ in 0..20 {
            let p = r.sample(&base, &mut rng);
            assert!((40.0..=60.0).contains(&p.robot.trunk_mass));
            p.validate().unwrap();
        }
        let unstable = Randomization {
            contact_stiffness: Some([1e5, 1e7]),
            ..Randomization::default()
        };
        let e = unstable.validate(&base).unwrap_err().to_string();
        assert!(
            e.contains("randomize_*") && e.contains("contact_stiffness"),
            "{e}"
        );
        let slippery_eps = Randomization {
            friction: Some([0.8, 1.0]),
            ..Randomization::default()
        };
        let e = slippery_eps.validate(&base).unwrap_err().to_string();
        assert!(
            e.starts_with("randomize_friction") && e.contains("friction_epsilon"),
            "{e}"
        );
        let inverted = Randomization {
            friction: Some([1.0, 0.5]),
            ..Randomization::default()
        };
        assert!(inverted
            .validate(&base)
            .unwrap_err()
            .to_string()
            .contains("randomize_friction"));
        assert_eq!(Randomization::default().sample(&base, &mut rng), base);
    }
}
