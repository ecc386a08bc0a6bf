//! N environments stepped in parallel across the cores (rayon), any [`Env`]: the native
//! vector env of both envs (`make_vec`). Every sub-environment owns its state and random
//! generator, so the results are bit-identical to N single environments with the same seeds,
//! whatever the number of threads.

use std::sync::Arc;

use rayon::prelude::*;

use crate::error::Error;
use crate::physics::lanes::Backend;

use super::env::Env;
use super::lanes::{step_envs, LaneCache};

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

/// A batch of environments with Gymnasium's NEXT_STEP autoreset: the step after a
/// sub-environment's episode ends resets it (its action is ignored, reward 0, neither
/// terminated nor truncated) and returns the first observation of the new episode.
pub struct Batch<E: Env> {
    envs: Vec<E>,
    pending_reset: Vec<bool>,
    pool: rayon::ThreadPool,
    backend: Backend,
    /// One lane group per chunk of [`Backend::width`] sub-envs.
    lanes: Vec<LaneCache>,
    obs_dim: usize,
    privileged_dim: usize,
    /// Observations, row-major (n, observation_dim).
    pub observations: Vec<f64>,
    /// Privileged vectors ([`Env::privileged`]), row-major (n, privileged_dim), written
    /// with the observations (empty when the env makes none).
    pub privileged: Vec<f64>,
    /// Per-sub-env step results of the last call.
    pub results: Vec<E::Step>,
    /// Per-sub-env episode summaries, valid where the episode just ended.
    pub summaries: Vec<E::Summary>,
    /// Whether each sub-env was reset by the last step (NEXT_STEP autoreset).
    pub was_reset: Vec<bool>,
}

impl<E: Env> Batch<E> {
    /// `n` environments of `config` on a pool of `threads` workers (0 = one per core); sub-env
    /// `i` starts from seed `i` until the first seeded reset.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a configuration out of range, `n` = 0 or a thread
    /// count out of range.
    pub fn new(config: E::Config, n: usize, threads: usize) -> Result<Self, Error> {
        let model = Arc::new(E::build_model(&config)?);
        let env = E::new(Arc::new(config), model)?;
        Batch::from_env(env, E::NO_STEP, n, threads)
    }

    /// `n` copies of `env` on a pool of `threads` workers (0 = one per core), each reporting
    /// `initial` until its first step; sub-env `i` starts from seed `i` (distinct generators
    /// even before a seeded reset).
    pub fn from_env(env: E, initial: E::Step, n: usize, threads: usize) -> Result<Self, Error> {
        if n == 0 {
            return Err(Error::invalid("num_envs", 0, "at least 1"));
        }
        let summary = env.summary();
        let obs_dim = env.observation_dim();
        let privileged_dim = env.privileged_dim();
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
            privileged_dim,
            observations: vec![0.0; n * obs_dim],
            privileged: vec![0.0; n * privileged_dim],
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

    /// Privileged components per sub-env (0: none).
    pub fn privileged_dim(&self) -> usize {
        self.privileged_dim
    }

    /// Writes sub-env `i`'s privileged vector into its row of [`Batch::privileged`].
    fn write_privileged(env: &E, row: usize, p: usize, privileged: &mut [f64]) {
        if p > 0 {
            env.privileged(&mut privileged[row * p..(row + 1) * p]);
        }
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
        let p = self.privileged_dim;
        for (i, env) in self.envs.iter().enumerate() {
            Self::write_privileged(env, i, p, &mut self.privileged);
        }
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
                Self::write_privileged(env, i, self.privileged_dim, &mut self.privileged);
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
        let pdim = self.privileged_dim;
        // One row per sub-env even without privileged vectors (empty chunks would not zip).
        let mut unused = Vec::new();
        let (privileged, p_row) = if pdim > 0 {
            (&mut self.privileged, pdim)
        } else {
            unused.resize(n, 0.0);
            (&mut unused, 1)
        };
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
                .zip(privileged.par_chunks_mut(p_row * w))
                .try_for_each(|((((((((envs, o), a), r), s), reset), p), cache), pv)| {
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
                    let steps = step_envs(&mut stepping, backend, cache)?;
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
                        Self::write_privileged(env, k, pdim, pv);
                    }
                    Ok(())
                })
        })
    }
}
