//! The hybrid CPG–ZMP reference (the thesis's future work b): the CPG keeps the timing and the
//! swing toe paths (eqs. 4.1–4.3); a ZMP reference built from the support polygons its phases
//! imply is turned by the LIPM preview controller ([`crate::gait::preview`]) into a horizontal
//! CoM reference, and every toe target is shifted the opposite way in the trunk frame, so that
//! the trunk follows that reference, before the inverse kinematics (eqs. 3.1–3.15).
//!
//! **ZMP reference rule.** At each preview sample `t + jT`, each leg's support point is the
//! centre of its foot (half a foot behind the predicted toe target, in the trunk frame: hip
//! position plus [`Cpg::predicted_support`]'s toe target minus [`NOMINAL_TOE_X`]), and the
//! reference is their centroid weighted by the legs' stance weights, which ramp by a smoothstep
//! over the first and last [`ZmpReferenceParams::transfer`] of each stance. In a trot's
//! diagonal support that is the midpoint of the stance diagonal; in a crawl's three-leg support
//! the centroid of the triangle; the ramps transfer it smoothly between them. Flight (no
//! weight) keeps the last reference.
//!
//! **Frames.** The reference and the CoM correction are in the trunk frame moving with the
//! gait's nominal advance (the stance toes' backward sweep is that advance seen from the trunk),
//! so the preview controller's cart-table state is the CoM's deviation from the nominal motion,
//! x forward and y left, m. With [`ZmpReferenceParams::gain`] = 0 the shift is exactly zero
//! and the references are the pure CPG's, bit for bit.

use std::sync::Mutex;

use crate::error::{check_range, Error};
use crate::gait::cpg::{Cpg, CpgParams, NOMINAL_TOE_X};
use crate::gait::preview::{CartTable, PreviewGains, PreviewParams, MAX_PREVIEW};

/// The hybrid's parameters: the LIPM, the preview controller and the correction's scale.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ZmpReferenceParams {
    /// Scale of the CoM correction applied to the toe targets, dimensionless (0: the pure
    /// CPG; 1: the LIPM's correction in full).
    pub gain: f64,
    /// CoM height z_c of the cart-table, m (the trunk centre sits 0.5 m above the soles).
    pub com_height: f64,
    /// Preview horizon, s.
    pub horizon: f64,
    /// Preview sample period T, s.
    pub period: f64,
    /// Weight R on the squared jerk increment against Q_e = 1 on the ZMP error, s⁶.
    pub jerk_weight: f64,
    /// Fraction of each stance over which a leg's weight ramps in and out, in (0, 0.5].
    pub transfer: f64,
    /// Body-frame hip positions (x, y) of the legs, m, leg order FL, FR, HL, HR.
    pub hips: [[f64; 2]; 4],
}

impl ZmpReferenceParams {
    /// Kajita et al.'s preview (Q_e = 1, R = 1e-6, T = 10 ms) over 1 s for the thesis robot:
    /// z_c = 0.5 m, full correction, 10 % transfer ramps, hips at (±0.6, ±0.3) m.
    pub const DEFAULT: ZmpReferenceParams = ZmpReferenceParams {
        gain: 1.0,
        com_height: 0.5,
        horizon: 1.0,
        period: 0.01,
        jerk_weight: 1e-6,
        transfer: 0.1,
        hips: [[0.6, 0.3], [0.6, -0.3], [-0.6, 0.3], [-0.6, -0.3]],
    };

    fn preview(&self) -> PreviewParams {
        PreviewParams {
            period: self.period,
            com_height: self.com_height,
            gravity: 9.81,
            tracking_weight: 1.0,
            jerk_weight: self.jerk_weight,
            horizon: self.horizon,
        }
    }

    /// Checks every parameter against its range; errors name it.
    pub fn validate(&self) -> Result<(), Error> {
        check_range("zmp_gain", self.gain, 0.0, 2.0)?;
        check_range("lipm_height", self.com_height, 0.1, 1.0)?;
        check_range("preview_horizon", self.horizon, self.period, 2.5)?;
        check_range("preview_period", self.period, 1e-3, 0.05)?;
        check_range("preview_jerk_weight", self.jerk_weight, 1e-12, 1.0)?;
        check_range("zmp_transfer", self.transfer, 1e-3, 0.5)?;
        if self.preview().samples() > MAX_PREVIEW {
            return Err(Error::invalid(
                "preview_horizon",
                self.horizon,
                &format!("at most {MAX_PREVIEW} preview periods"),
            ));
        }
        Ok(())
    }
}

/// The preview gains of `params`, computed once per process and parameter set (a pure
/// function of them: a cached value is the one that would be computed, bit for bit).
fn gains(params: &PreviewParams) -> Result<PreviewGains, Error> {
    const CAPACITY: usize = 64;
    static CACHE: Mutex<Vec<PreviewGains>> = Mutex::new(Vec::new());
    let lookup = |c: &Vec<PreviewGains>| c.iter().find(|g| g.params == *params).copied();
    if let Some(hit) = lookup(&CACHE.lock().unwrap_or_else(|e| e.into_inner())) {
        return Ok(hit);
    }
    let value = PreviewGains::new(*params)?;
    let mut cache = CACHE.lock().unwrap_or_else(|e| e.into_inner());
    if lookup(&cache).is_none() {
        if cache.len() == CAPACITY {
            cache.remove(0);
        }
        cache.push(value);
    }
    Ok(value)
}

/// The hybrid's state: the two cart-tables (x, y), the previewed ZMP references and the
/// current CoM correction. `Copy` (fixed arrays), like the walker that holds it.
#[derive(Clone, Copy, Debug)]
pub struct ZmpReference {
    params: ZmpReferenceParams,
    gains: PreviewGains,
    carts: [CartTable; 2],
    /// Ring of the previewed references (x, y), m: `samples + 1` entries from `head`.
    refs: [[f64; 2]; MAX_PREVIEW + 1],
    head: usize,
    /// The CPG parameters the ring was predicted for (`None`: not yet filled).
    predicted_for: Option<CpgParams>,
    /// CPG time of the last update and time since the last preview sample, s.
    last_time: f64,
    since_sample: f64,
    shift: [f64; 2],
}

impl ZmpReference {
    /// The hybrid with `params` (validated), the carts at rest at the nominal motion.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first bad parameter.
    pub fn new(params: ZmpReferenceParams) -> Result<ZmpReference, Error> {
        params.validate()?;
        Ok(ZmpReference {
            params,
            gains: gains(&params.preview())?,
            carts: [CartTable::at(0.0); 2],
            refs: [[0.0; 2]; MAX_PREVIEW + 1],
            head: 0,
            predicted_for: None,
            last_time: 0.0,
            since_sample: 0.0,
            shift: [0.0; 2],
        })
    }

    /// Takes the parameters `params` (validated) from the next update on, the carts keeping
    /// their state: the preview gains are those of the new LIPM and horizon, and the previewed
    /// references are refilled at the next update. Nothing changes when `params` are the
    /// ones in use.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first bad parameter; nothing changes.
    pub fn retune(&mut self, params: ZmpReferenceParams) -> Result<(), Error> {
        if params == self.params {
            return Ok(());
        }
        params.validate()?;
        self.gains = gains(&params.preview())?;
        self.params = params;
        self.predicted_for = None;
        Ok(())
    }

    /// Starts following a CPG whose time is now `time` (s).
    pub fn start_at(&mut self, time: f64) {
        self.last_time = time;
        self.since_sample = 0.0;
    }

    /// Its parameters.
    pub fn params(&self) -> ZmpReferenceParams {
        self.params
    }

    /// The CoM correction of the last update (x forward, y left, trunk frame), m: the shift
    /// that [`crate::gait::closed_loop::Walker`] subtracts from every toe target.
    pub fn shift(&self) -> [f64; 2] {
        self.shift
    }

    /// The ZMP reference now (trunk frame, m).
    pub fn zmp_reference(&self) -> [f64; 2] {
        self.refs[self.head]
    }

    /// The support centroid `ahead` s from now (module docs), or `fallback` in flight.
    fn centroid(&self, cpg: &Cpg, ahead: f64, fallback: [f64; 2]) -> [f64; 2] {
        let support = cpg.predicted_support(ahead, self.params.transfer);
        let (mut sum, mut weight) = ([0.0; 2], 0.0);
        for (leg, ([x, y], w)) in support.iter().enumerate() {
            let hip = self.params.hips[leg];
            sum[0] += w * (hip[0] + x - NOMINAL_TOE_X);
            sum[1] += w * (hip[1] + y);
            weight += w;
        }
        if weight > 0.0 {
            [sum[0] / weight, sum[1] / weight]
        } else {
            fallback
        }
    }

    /// Follows `cpg` to its current time: refills the previewed references when its
    /// parameters changed, then steps the cart-tables once per elapsed preview period, each
    /// time previewing the newest sample. Returns the CoM correction (x, y), m.
    pub fn update(&mut self, cpg: &Cpg) -> [f64; 2] {
        let period = self.params.period;
        let n = self.gains.samples();
        let ring = n + 1;
        if self.predicted_for != Some(cpg.params()) {
            let mut last = self.refs[self.head];
            for j in 0..ring {
                last = self.centroid(cpg, (j as f64) * period - self.since_sample, last);
                self.refs[(self.head + j) % ring] = last;
            }
            self.predicted_for = Some(cpg.params());
        }
        self.since_sample += cpg.time() - self.last_time;
        self.last_time = cpg.time();
        while self.since_sample >= period - 1e-12 {
            self.since_sample -= period;
            for axis in 0..2 {
                let (refs, head) = (&self.refs, self.head);
                self.carts[axis].step(&self.gains, |j| refs[(head + j) % ring][axis]);
            }
            let newest = self.refs[(self.head + n) % ring];
            self.head = (self.head + 1) % ring;
            self.refs[(self.head + n) % ring] =
                self.centroid(cpg, (n as f64) * period - self.since_sample, newest);
        }
        let g = self.params.gain;
        // At gain 0 the shift is +0 exactly (g x is −0 for x < 0, and y − (−0) would turn a
        // −0 target into +0): x − (+0) = x for every x, so the references keep their bits.
        self.shift = if g == 0.0 {
            [0.0; 2]
        } else {
            [g * self.carts[0].state.x, g * self.carts[1].state.x]
        };
        self.shift
    }
}
