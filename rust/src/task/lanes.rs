//! `QuadTrot-v0` and `QuadCPG-v0` environments stepped in lock-step SIMD lanes ([`crate::physics::lanes`]): the
//! batch fitness evaluation ([`crate::task::batch::evaluate_groups`]) and the native vector env's
//! step ([`crate::task::batch::Batch::step`]) run groups of `W` environments, one per lane,
//! each physics step of the group one [`step_lanes`] call. Every environment keeps its own
//! state, generator and model, and the lanes give the scalar step's bits, so the results are
//! those of the environments stepped alone, whatever the grouping, the width or the threads.
//!
//! Environments of one group need not be at the same point: a lane whose decision's physics
//! ended (its decision interval done, a fall, a divergence) is idle (masked) until the group's
//! others finish theirs; in [`evaluate_lanes`] a lane whose episode ended takes the next episode of
//! the queue at once.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

use rayon::prelude::*;

use crate::error::Error;
use crate::physics::lanes::{step_lanes, Backend, Isa, Lane, LaneModel, LaneScratch};
use crate::physics::model::Model;
use crate::task::action::Units;
use crate::task::batch::Episode;
use crate::task::env::{EnvCore, EpisodeSummary, StepResult};
use crate::task::quadcpg::env::{CpgStep, QuadCpgEnv};

/// An environment whose step interleaves with others' in lock-step lanes: `QuadTrot-v0`'s
/// [`EnvCore`] and `QuadCPG-v0`'s [`QuadCpgEnv`], whose `step` is exactly `begin`, then
/// `next_lane` → physics step → `after_physics` until `next_lane` gives `None`, then `finish`.
pub trait LockStep {
    /// What a step returns.
    type Step;
    /// Starts a step with a normalised `action` (checked; on error nothing changes).
    fn begin(&mut self, action: &[f64]) -> Result<(), Error>;
    /// The next physics step as a lane, or `None` when the step's physics is over.
    fn next_lane(&mut self) -> Option<Lane<'_>>;
    /// Completes the physics step of `next_lane` whose outcome is `stepped`.
    fn after_physics(&mut self, stepped: Result<(), Error>);
    /// Ends the step whose physics is over.
    fn finish(&mut self) -> Self::Step;
    /// The model in use.
    fn model_arc(&self) -> &Arc<Model>;
}

impl LockStep for EnvCore {
    type Step = StepResult;
    fn begin(&mut self, action: &[f64]) -> Result<(), Error> {
        self.begin_decision(action, Units::Normalized)
    }
    fn next_lane(&mut self) -> Option<Lane<'_>> {
        EnvCore::next_lane(self)
    }
    fn after_physics(&mut self, stepped: Result<(), Error>) {
        EnvCore::after_physics(self, stepped)
    }
    fn finish(&mut self) -> StepResult {
        self.finish_decision()
    }
    fn model_arc(&self) -> &Arc<Model> {
        EnvCore::model_arc(self)
    }
}

impl LockStep for QuadCpgEnv {
    type Step = CpgStep;
    fn begin(&mut self, action: &[f64]) -> Result<(), Error> {
        self.begin_step(action)
    }
    fn next_lane(&mut self) -> Option<Lane<'_>> {
        QuadCpgEnv::next_lane(self)
    }
    fn after_physics(&mut self, stepped: Result<(), Error>) {
        QuadCpgEnv::after_physics(self, stepped)
    }
    fn finish(&mut self) -> CpgStep {
        self.finish_step()
    }
    fn model_arc(&self) -> &Arc<Model> {
        QuadCpgEnv::model_arc(self)
    }
}

/// A group of `W` lanes: the packed models (re-packed when a lane's model changes, e.g. at a
/// randomised reset) and the scratch.
struct LaneGroup<const W: usize> {
    model: LaneModel<W>,
    packed: [Option<Arc<Model>>; W],
    scratch: Box<LaneScratch<W>>,
    isa: Isa,
}

impl<const W: usize> LaneGroup<W> {
    fn new(model: &Model, isa: Isa) -> LaneGroup<W> {
        LaneGroup {
            model: LaneModel::new(model),
            packed: std::array::from_fn(|_| None),
            scratch: LaneScratch::new(),
            isa,
        }
    }

    /// One physics step of every environment of `envs` (at most `W`; `None` = idle lane)
    /// whose decision has physics left. Returns whether any stepped.
    fn step<E: LockStep>(&mut self, envs: &mut [Option<&mut E>]) -> Result<bool, Error> {
        for (l, env) in envs.iter().enumerate() {
            if let Some(env) = env {
                let model = env.model_arc();
                if !self.packed[l]
                    .as_ref()
                    .is_some_and(|p| Arc::ptr_eq(p, model))
                {
                    self.model.set_lane(l, model)?;
                    self.packed[l] = Some(model.clone());
                }
            }
        }
        let mut it = envs.iter_mut();
        let mut lanes: [Option<Lane<'_>>; W] = std::array::from_fn(|_| {
            it.next()
                .and_then(|e| e.as_mut())
                .and_then(|e| e.next_lane())
        });
        let any = lanes.iter().any(Option::is_some);
        if !any {
            return Ok(false);
        }
        let results = step_lanes(&self.model, &mut lanes, &mut self.scratch, self.isa);
        for (env, r) in envs.iter_mut().zip(results) {
            if let (Some(env), Some(r)) = (env, r) {
                env.after_physics(r);
            }
        }
        Ok(true)
    }
}

/// Runs one step of every `(env, action)` of a group (at most `W`) in lock-step.
fn decide_group<const W: usize, E: LockStep>(
    group: &mut LaneGroup<W>,
    envs: &mut [(&mut E, &[f64])],
) -> Result<Vec<E::Step>, Error> {
    for (env, action) in envs.iter_mut() {
        env.begin(action)?;
    }
    let mut refs: Vec<Option<&mut E>> = envs.iter_mut().map(|(e, _)| Some(&mut **e)).collect();
    while group.step(&mut refs)? {}
    Ok(refs
        .into_iter()
        .map(|e| e.expect("every lane is busy").finish())
        .collect())
}

/// A lane group kept from one batch step to the next (one per chunk of a
/// [`crate::task::batch::Batch`]), so that its scratch is allocated and its models packed
/// once rather than at every step.
#[derive(Default)]
pub struct LaneCache(Option<CachedGroup>);

enum CachedGroup {
    Four(Box<LaneGroup<4>>),
    Eight(Box<LaneGroup<8>>),
}

/// One step of each `(env, action)` (normalised actions), in lock-step groups of the
/// backend's width ([`Backend::Scalar`]: each alone, [`run_physics`]), reusing `cache`.
pub fn step_envs<E: LockStep>(
    envs: &mut [(&mut E, &[f64])],
    backend: Backend,
    cache: &mut LaneCache,
) -> Result<Vec<E::Step>, Error> {
    let Some(first) = envs.first() else {
        return Ok(Vec::new());
    };
    let Backend::Lanes(isa) = backend else {
        return envs
            .iter_mut()
            .map(|(env, action)| {
                env.begin(action)?;
                run_physics(*env);
                Ok(env.finish())
            })
            .collect();
    };
    let model = first.0.model_arc();
    let fits = match &cache.0 {
        Some(CachedGroup::Four(g)) => backend.width() == 4 && g.isa == isa,
        Some(CachedGroup::Eight(g)) => backend.width() == 8 && g.isa == isa,
        None => false,
    };
    if !fits {
        cache.0 = Some(if backend.width() == 8 {
            CachedGroup::Eight(Box::new(LaneGroup::new(model, isa)))
        } else {
            CachedGroup::Four(Box::new(LaneGroup::new(model, isa)))
        });
    }
    match cache.0.as_mut().expect("just filled") {
        CachedGroup::Four(g) => chunked(envs, 4, |c| decide_group(g, c)),
        CachedGroup::Eight(g) => chunked(envs, 8, |c| decide_group(g, c)),
    }
}

/// Runs the physics of the step `env` began, alone (the scalar step): what a step does
/// between `begin` and `finish` outside a lock-step group.
pub fn run_physics<E: LockStep>(env: &mut E) {
    while let Some(lane) = env.next_lane() {
        let stepped = crate::physics::step::step(lane.model, lane.state, lane.data, lane.controls);
        env.after_physics(stepped);
    }
}

fn chunked<T, R>(
    items: &mut [T],
    width: usize,
    mut f: impl FnMut(&mut [T]) -> Result<Vec<R>, Error>,
) -> Result<Vec<R>, Error> {
    let mut out = Vec::with_capacity(items.len());
    for c in items.chunks_mut(width) {
        out.extend(f(c)?);
    }
    Ok(out)
}

/// The episodes of [`crate::task::batch::evaluate_groups`] on lock-step lanes: `threads`
/// workers each run one group of `W` lanes over a shared queue of `episodes` (episode `i`:
/// its template of `templates` reset with its seed, its action held), a lane taking the next
/// episode as soon as its own ends, whatever its template; `lanes` = (instruction set, `W` =
/// 4 or 8); the templates share one lane structure
/// ([`crate::physics::lanes::same_structure`]). Each episode's summary or error, in order.
pub fn evaluate_lanes(
    templates: &[EnvCore],
    episodes: &[Episode<'_>],
    cancel: &AtomicBool,
    lanes: (Isa, usize),
    pool: &rayon::ThreadPool,
) -> Vec<Result<EpisodeSummary, Error>> {
    let (isa, width) = lanes;
    let n = episodes.len();
    let Some(first) = episodes.first() else {
        return Vec::new();
    };
    let model = templates[first.template].model();
    let next = AtomicUsize::new(0);
    let workers = pool
        .current_num_threads()
        .clamp(1, n.div_ceil(width).max(1));
    let job = Job {
        templates,
        episodes,
        cancel,
        next: &next,
    };
    let parts: Vec<Vec<(usize, Result<EpisodeSummary, Error>)>> = pool.install(|| {
        (0..workers)
            .into_par_iter()
            .map(|_| {
                if width == 8 {
                    job.run(&mut LaneGroup::<8>::new(model, isa))
                } else {
                    job.run(&mut LaneGroup::<4>::new(model, isa))
                }
            })
            .collect()
    });
    let mut out: Vec<Option<Result<EpisodeSummary, Error>>> = (0..n).map(|_| None).collect();
    for (i, r) in parts.into_iter().flatten() {
        out[i] = Some(r);
    }
    out.into_iter()
        .map(|r| r.unwrap_or_else(|| Err(interrupted())))
        .collect()
}

/// The error of an evaluation stopped by its cancel flag (Ctrl-C).
pub(crate) fn interrupted() -> Error {
    Error::invalid("evaluate", "interrupted", "no interrupt")
}

/// The shared queue of [`evaluate_lanes`].
struct Job<'a> {
    templates: &'a [EnvCore],
    episodes: &'a [Episode<'a>],
    cancel: &'a AtomicBool,
    next: &'a AtomicUsize,
}

/// A lane of [`Job::run`]: its environment and the index of the template it was cloned from.
struct Slot {
    env: EnvCore,
    template: usize,
}

impl Job<'_> {
    /// Starts the next episode of the queue in `slot` (cloning its template when it differs
    /// from the slot's); its index, or `None` when the queue is empty (or an episode failed
    /// to start, whose error is pushed to `out`).
    fn start(
        &self,
        slot: &mut Slot,
        out: &mut Vec<(usize, Result<EpisodeSummary, Error>)>,
    ) -> Option<usize> {
        loop {
            let i = self.next.fetch_add(1, Ordering::Relaxed);
            let episode = self.episodes.get(i)?;
            if slot.template != episode.template {
                slot.env = self.templates[episode.template].clone();
                slot.template = episode.template;
            }
            slot.env.reset(episode.seed);
            match slot.env.begin_decision(episode.action, episode.units) {
                Ok(()) => return Some(i),
                Err(e) => out.push((i, Err(e))),
            }
        }
    }

    fn run<const W: usize>(
        &self,
        group: &mut LaneGroup<W>,
    ) -> Vec<(usize, Result<EpisodeSummary, Error>)> {
        let mut out = Vec::new();
        let first = self.episodes[0].template;
        let mut slots: Vec<Slot> = (0..W)
            .map(|_| Slot {
                env: self.templates[first].clone(),
                template: first,
            })
            .collect();
        let mut jobs: Vec<Option<usize>> =
            slots.iter_mut().map(|s| self.start(s, &mut out)).collect();
        while jobs.iter().any(Option::is_some) {
            if self.cancel.load(Ordering::Relaxed) {
                return out;
            }
            let stepped = {
                let mut refs: Vec<Option<&mut EnvCore>> = slots
                    .iter_mut()
                    .zip(&jobs)
                    .map(|(s, j)| j.map(|_| &mut s.env))
                    .collect();
                group.step(&mut refs)
            };
            if let Err(e) = stepped {
                for j in jobs.iter_mut().filter_map(Option::take) {
                    out.push((j, Err(e.clone())));
                }
                return out;
            }
            for (slot, job) in slots.iter_mut().zip(jobs.iter_mut()) {
                let Some(i) = *job else { continue };
                if slot.env.decision_pending() {
                    continue;
                }
                slot.env.finish_decision();
                if !slot.env.is_done() {
                    let episode = &self.episodes[i];
                    if let Err(e) = slot.env.begin_decision(episode.action, episode.units) {
                        out.push((i, Err(e)));
                        *job = self.start(slot, &mut out);
                    }
                    continue;
                }
                out.push((i, Ok(slot.env.summary())));
                *job = self.start(slot, &mut out);
            }
        }
        out
    }
}
