//! N environments stepped in parallel across the cores (rayon) — any [`BatchEnv`]: the
//! `QuadTrot-v0` [`EnvCore`] or `QuadCPG-v0`'s env — and the batch fitness evaluation used by
//! the GA and CMA-ES. Every sub-environment owns its state and random
//! generator, so the results are bit-identical to N single environments with the same seeds,
//! whatever the number of threads.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use rayon::prelude::*;

use crate::error::Error;
use crate::physics::lanes::{same_structure, Backend};
use crate::physics::model::Model;
use crate::task::action::Units;
use crate::task::env::{EnvConfig, EnvCore, EpisodeSummary, StepResult};
use crate::task::lanes::LaneCache;
use crate::task::observation::OBS_DIM;

/// Most worker threads a pool may have.
pub const MAX_THREADS: usize = 256;

/// A thread pool of `threads` workers (0 = one per core; at most [`MAX_THREADS`]).
pub fn thread_pool(threads: usize) -> Result<rayon::ThreadPool, Error> {
    if threads > MAX_THREADS {
        return Err(Error::invalid(
            "num_threads",
            threads,
            &format!("an integer in [0, {MAX_THREADS}]"),
        ));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| {
            Error::invalid(
                "num_threads",
                threads,
                &format!("a usable thread count ({e})"),
            )
        })
}

/// What [`Batch`] needs of an environment: seeded and continued resets, a checked step, the
/// observation writer and the episode summary. Implemented by `QuadTrot-v0`'s [`EnvCore`]
/// (here) and `QuadCPG-v0`'s [`crate::task::quadcpg::env::QuadCpgEnv`].
pub trait BatchEnv: Clone + Send {
    /// What a step returns.
    type Step: Copy + Send;
    /// What an episode's end reports.
    type Summary: Copy + Send;
    /// Starts an episode with a generator seeded by `seed`.
    fn reset(&mut self, seed: u64);
    /// Starts an episode continuing the generator.
    fn reset_with_rng(&mut self);
    /// One step with `action` (checked by the env; on error nothing changes).
    fn step(&mut self, action: &[f64]) -> Result<Self::Step, Error>;
    /// Writes the observation into `out` ([`BatchEnv::observation_dim`] entries).
    fn observation(&self, out: &mut [f64]);
    /// The episode summary so far.
    fn summary(&self) -> Self::Summary;
    /// Action components.
    fn action_dim(&self) -> usize;
    /// Observation components.
    fn observation_dim(&self) -> usize;
    /// Whether `step` ended the episode (terminated or truncated).
    fn ended(step: &Self::Step) -> bool;
    /// The result an autoreset step reports (it did nothing), after `previous`.
    fn autoreset_step(&self, previous: &Self::Step) -> Self::Step;
    /// One step of each `(env, action)` of a group of at most [`Backend::width`]: by default
    /// one after another; `QuadTrot-v0` runs the group in lock-step SIMD lanes
    /// ([`crate::task::lanes`]), with the same bits.
    fn step_group(
        envs: &mut [(&mut Self, &[f64])],
        _backend: Backend,
        _cache: &mut LaneCache,
    ) -> Result<Vec<Self::Step>, Error> {
        envs.iter_mut().map(|(e, a)| e.step(a)).collect()
    }
}

impl BatchEnv for EnvCore {
    type Step = StepResult;
    type Summary = EpisodeSummary;
    fn reset(&mut self, seed: u64) {
        EnvCore::reset(self, seed)
    }
    fn reset_with_rng(&mut self) {
        EnvCore::reset_with_rng(self)
    }
    fn step(&mut self, action: &[f64]) -> Result<StepResult, Error> {
        EnvCore::step(self, action)
    }
    fn observation(&self, out: &mut [f64]) {
        EnvCore::observation(self, out)
    }
    fn summary(&self) -> EpisodeSummary {
        EnvCore::summary(self)
    }
    fn action_dim(&self) -> usize {
        self.config().action_dim()
    }
    fn observation_dim(&self) -> usize {
        OBS_DIM
    }
    fn ended(step: &StepResult) -> bool {
        step.terminated || step.truncated
    }
    /// Zero, keeping the step size in use.
    fn autoreset_step(&self, previous: &StepResult) -> StepResult {
        StepResult {
            step_size: previous.step_size,
            ..StepResult::zero()
        }
    }
    fn step_group(
        envs: &mut [(&mut EnvCore, &[f64])],
        backend: Backend,
        cache: &mut LaneCache,
    ) -> Result<Vec<StepResult>, Error> {
        crate::task::lanes::step_envs(envs, backend, cache)
    }
}

/// A batch of environments with Gymnasium's NEXT_STEP autoreset: the step after a
/// sub-environment's episode ends resets it (its action is ignored, reward 0, neither
/// terminated nor truncated) and returns the first observation of the new episode.
pub struct Batch<E: BatchEnv = EnvCore> {
    envs: Vec<E>,
    pending_reset: Vec<bool>,
    pool: rayon::ThreadPool,
    backend: Backend,
    /// One lane group per chunk of [`Backend::width`] sub-envs.
    lanes: Vec<LaneCache>,
    obs_dim: usize,
    /// Observations, row-major (n, observation_dim).
    pub observations: Vec<f64>,
    /// Per-sub-env step results of the last call.
    pub results: Vec<E::Step>,
    /// Per-sub-env episode summaries, valid where the episode just ended.
    pub summaries: Vec<E::Summary>,
    /// Whether each sub-env was reset by the last step (NEXT_STEP autoreset).
    pub was_reset: Vec<bool>,
}

impl Batch {
    /// `n` copies of the `QuadTrot-v0` environment on a pool of `threads` workers.
    pub fn new(config: EnvConfig, n: usize, threads: usize) -> Result<Batch, Error> {
        let model = Arc::new(config.build_model()?);
        let env = EnvCore::new(Arc::new(config), model)?;
        let zero = StepResult::zero();
        Batch::from_env(env, zero, n, threads)
    }
}

impl<E: BatchEnv> Batch<E> {
    /// `n` copies of `env` on a pool of `threads` workers (0 = one per core), each reporting
    /// `initial` until its first step; sub-env `i` starts from seed `i` (distinct generators
    /// even before a seeded reset).
    pub fn from_env(env: E, initial: E::Step, n: usize, threads: usize) -> Result<Self, Error> {
        if n == 0 {
            return Err(Error::invalid("num_envs", 0, "at least 1"));
        }
        let summary = env.summary();
        let obs_dim = env.observation_dim();
        let envs = (0..n)
            .map(|i| {
                let mut e = env.clone();
                e.reset(i as u64);
                e
            })
            .collect();
        Ok(Batch {
            envs,
            pending_reset: vec![false; n],
            pool: thread_pool(threads)?,
            backend: crate::physics::lanes::backend()?,
            lanes: Vec::new(),
            obs_dim,
            observations: vec![0.0; n * obs_dim],
            results: vec![initial; n],
            summaries: vec![summary; n],
            was_reset: vec![false; n],
        })
    }

    /// How the sub-envs' physics is stepped (default: `QUADGAIT_SIMD`, see
    /// [`crate::physics::lanes::backend`]).
    pub fn backend(&self) -> Backend {
        self.backend
    }

    /// Sets how the sub-envs' physics is stepped (the results are the same bits either way).
    pub fn set_backend(&mut self, backend: Backend) {
        self.backend = backend;
        self.lanes.clear();
    }

    /// Number of sub-environments.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Whether the batch is empty (never: construction requires n ≥ 1).
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// Observation components per sub-env.
    pub fn observation_dim(&self) -> usize {
        self.obs_dim
    }

    /// Action components per sub-env.
    pub fn action_dim(&self) -> usize {
        self.envs[0].action_dim()
    }

    /// Resets every sub-env, sub-env `i` with `seeds[i]` (or continuing its generator).
    pub fn reset(&mut self, seeds: Option<&[u64]>) -> Result<(), Error> {
        if let Some(s) = seeds {
            if s.len() != self.envs.len() {
                return Err(Error::invalid(
                    "seed",
                    format!("{} seeds", s.len()),
                    &format!("{} seeds", self.envs.len()),
                ));
            }
        }
        let d = self.obs_dim;
        let obs = &mut self.observations;
        self.pool.install(|| {
            self.envs
                .par_iter_mut()
                .zip(obs.par_chunks_mut(d))
                .enumerate()
                .for_each(|(i, (env, o))| {
                    match seeds {
                        Some(s) => env.reset(s[i]),
                        None => env.reset_with_rng(),
                    }
                    env.observation(o);
                })
        });
        self.pending_reset.iter_mut().for_each(|p| *p = false);
        Ok(())
    }

    /// Resets at once the sub-envs whose episode ended in the last step (the same-step reset
    /// Stable-Baselines3 expects), continuing their generators, and updates their
    /// observations; returns which were reset. The next step then steps them normally.
    pub fn reset_finished(&mut self) -> Vec<bool> {
        let reset: Vec<bool> = self.pending_reset.clone();
        let d = self.obs_dim;
        for (i, env) in self.envs.iter_mut().enumerate() {
            if self.pending_reset[i] {
                env.reset_with_rng();
                env.observation(&mut self.observations[i * d..(i + 1) * d]);
                self.pending_reset[i] = false;
            }
        }
        reset
    }

    /// Steps every sub-env with its row of `actions` (row-major (n, action_dim)), checked for
    /// shape and finiteness before anything is simulated.
    pub fn step(&mut self, actions: &[f64]) -> Result<(), Error> {
        let dim = self.action_dim();
        let n = self.envs.len();
        if actions.len() != n * dim {
            return Err(Error::invalid(
                "actions",
                format!("{} values", actions.len()),
                &format!("shape ({n}, {dim})"),
            ));
        }
        crate::error::check_finite("actions", actions)?;
        let d = self.obs_dim;
        let w = self.backend.width();
        let backend = self.backend;
        self.lanes.resize_with(n.div_ceil(w), LaneCache::default);
        let lanes = &mut self.lanes;
        let obs = &mut self.observations;
        let results = &mut self.results;
        let summaries = &mut self.summaries;
        let was_reset = &mut self.was_reset;
        let pending = &mut self.pending_reset;
        self.pool.install(|| {
            self.envs
                .par_chunks_mut(w)
                .zip(obs.par_chunks_mut(d * w))
                .zip(actions.par_chunks(dim * w))
                .zip(results.par_chunks_mut(w))
                .zip(summaries.par_chunks_mut(w))
                .zip(was_reset.par_chunks_mut(w))
                .zip(pending.par_chunks_mut(w))
                .zip(lanes.par_iter_mut())
                .try_for_each(|(((((((envs, o), a), r), s), reset), p), cache)| {
                    let mut stepping = Vec::with_capacity(envs.len());
                    let mut index = Vec::with_capacity(envs.len());
                    for (k, env) in envs.iter_mut().enumerate() {
                        if p[k] {
                            env.reset_with_rng();
                            r[k] = env.autoreset_step(&r[k]);
                            reset[k] = true;
                            p[k] = false;
                        } else {
                            stepping.push((env, &a[k * dim..(k + 1) * dim]));
                            index.push(k);
                        }
                    }
                    let steps = E::step_group(&mut stepping, backend, cache)?;
                    drop(stepping);
                    for (k, step) in index.into_iter().zip(steps) {
                        r[k] = step;
                        reset[k] = false;
                        if E::ended(&step) {
                            s[k] = envs[k].summary();
                            p[k] = true;
                        }
                    }
                    for (k, env) in envs.iter().enumerate() {
                        env.observation(&mut o[k * d..(k + 1) * d]);
                    }
                    Ok(())
                })
        })
    }
}

/// The episodes of one configuration in [`evaluate_groups`]: row `i` of `actions` (row-major
/// (n, `config.action_dim()`), in `units`) held constant for a whole episode reset with
/// `seeds[i]`.
#[derive(Clone, Debug)]
pub struct EpisodeGroup<'a> {
    /// The environment of every episode of the group.
    pub config: EnvConfig,
    /// The actions, one row per episode.
    pub actions: &'a [f64],
    /// The reset seed of each episode.
    pub seeds: &'a [u64],
    /// The actions' units.
    pub units: Units,
}

/// One episode of [`evaluate_groups`]: the index of its group's template environment, its
/// action row (in `units`) and its reset seed.
#[derive(Clone, Copy, Debug)]
pub struct Episode<'a> {
    /// Index of the template environment (the group).
    pub template: usize,
    /// The action held for the whole episode.
    pub action: &'a [f64],
    /// The action's units.
    pub units: Units,
    /// The reset seed.
    pub seed: u64,
}

/// Runs the episodes of several configurations (e.g. a GA generation whose individuals have
/// different decision intervals and episode lengths) as one batch on `threads` workers (0 =
/// one per core), so that they share the threads and fill the lock-step lanes together; the
/// summaries of each group, in its row order. Lanes hold models of one structure (tree,
/// terrain, cone flag, [`same_structure`]): the groups of each structure form one queue, and
/// the queues run side by side. Every episode gives the bits it gives alone
/// (groups whose physics configuration, model and terrain, is equal share one built model:
/// the same model). Setting `cancel` stops every episode at its next decision (with an
/// error); otherwise the first failing episode's error, in group and row order.
pub fn evaluate_groups(
    groups: &[EpisodeGroup<'_>],
    threads: usize,
    cancel: &AtomicBool,
) -> Result<Vec<Vec<EpisodeSummary>>, Error> {
    let mut models: Vec<(&EnvConfig, Arc<Model>)> = Vec::new();
    let mut templates = Vec::with_capacity(groups.len());
    let mut episodes = Vec::new();
    for (g, group) in groups.iter().enumerate() {
        let (config, dim, n) = (&group.config, group.config.action_dim(), group.seeds.len());
        let name = format!("groups[{g}].params");
        if group.actions.len() != n * dim {
            return Err(Error::invalid(
                &name,
                format!("{} values", group.actions.len()),
                &format!("shape ({n}, {dim}) to match {n} seeds"),
            ));
        }
        crate::error::check_finite(&name, group.actions)?;
        let built = models
            .iter()
            .find(|(c, _)| c.model == config.model && c.terrain == config.terrain);
        let model = match built {
            Some((_, model)) => model.clone(),
            None => {
                let model = Arc::new(config.build_model()?);
                models.push((config, model.clone()));
                model
            }
        };
        templates.push(EnvCore::new(Arc::new(config.clone()), model)?);
        episodes.extend(
            group
                .actions
                .chunks(dim)
                .zip(group.seeds)
                .map(|(action, &seed)| Episode {
                    template: g,
                    action,
                    units: group.units,
                    seed,
                }),
        );
    }
    let pool = thread_pool(threads)?;
    let backend = crate::physics::lanes::backend()?;
    // Lanes hold models of one structure (tree, terrain, cone flag): each class of groups runs
    // as its own queue.
    let mut classes: Vec<(usize, Vec<usize>)> = Vec::new();
    for (i, e) in episodes.iter().enumerate() {
        let model = templates[e.template].model();
        match classes
            .iter_mut()
            .find(|(t, _)| same_structure(templates[*t].model(), model))
        {
            Some((_, members)) => members.push(i),
            None => classes.push((e.template, vec![i])),
        }
    }
    let mut results: Vec<Option<Result<EpisodeSummary, Error>>> =
        (0..episodes.len()).map(|_| None).collect();
    // The classes run side by side on the pool (a class's workers are pool tasks, so a
    // thread that finishes one class's queue steals another's work).
    let done: Vec<Vec<Result<EpisodeSummary, Error>>> = pool.install(|| {
        classes
            .par_iter()
            .map(|(_, members)| {
                let queue: Vec<Episode<'_>> = members.iter().map(|&i| episodes[i]).collect();
                run_episodes(&templates, &queue, backend, &pool, cancel)
            })
            .collect()
    });
    for ((_, members), done) in classes.into_iter().zip(done) {
        for (i, r) in members.into_iter().zip(done) {
            results[i] = Some(r);
        }
    }
    let summaries = results
        .into_iter()
        .map(|r| r.expect("every episode ran"))
        .collect::<Result<Vec<_>, Error>>()?;
    let mut rest = summaries.into_iter();
    Ok(groups
        .iter()
        .map(|g| rest.by_ref().take(g.seeds.len()).collect())
        .collect())
}

/// Runs `episodes` (of templates of one lane structure) on `pool`, in lock-step lanes when
/// `backend` has them and the episodes fill them; each episode's summary or error, in order.
fn run_episodes(
    templates: &[EnvCore],
    episodes: &[Episode<'_>],
    backend: Backend,
    pool: &rayon::ThreadPool,
    cancel: &AtomicBool,
) -> Vec<Result<EpisodeSummary, Error>> {
    // Fewer episodes than lanes would leave lanes idle all along: the scalar path is faster.
    if let (Backend::Lanes(isa), true) = (backend, episodes.len() >= backend.width()) {
        return crate::task::lanes::evaluate_lanes(
            templates,
            episodes,
            cancel,
            (isa, backend.width()),
            pool,
        );
    }
    pool.install(|| {
        episodes
            .par_iter()
            .map(|e| {
                let mut env = templates[e.template].clone();
                env.reset(e.seed);
                while !env.is_done() {
                    if cancel.load(Ordering::Relaxed) {
                        return Err(crate::task::lanes::interrupted());
                    }
                    match e.units {
                        Units::Normalized => env.step(e.action)?,
                        Units::Physical => env.step_physical(e.action)?,
                    };
                }
                Ok(env.summary())
            })
            .collect()
    })
}
