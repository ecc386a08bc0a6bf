//! The immutable robot model: the kinematic tree, inertias, joint limits, contact points and
//! every physical parameter of the thesis quadruped (Table 3.1, Fig. 3.1, §3.1–3.3, §5.4.1).
//!
//! Frames, units, the zero posture and the body, joint, leg and contact-point order are stated
//! once, in `docs/conventions.md`; each field below names its own frame and unit.
//!
//! # Link boxes (Table 3.1)
//! Table 3.1 gives L×W×H. For the legs L runs along the link, W is the lateral (y) width and
//! H the remaining thickness. Table 3.1 prints the ankle link's height as 0.5 m; that is read
//! as 0.05 m (a 0.5 m tall foot would be taller than the whole leg and would not fit the
//! drawing of Fig. 3.2). Inertias are those of uniform boxes. The hip link between hip1 and
//! hip2 has no length and no mass, so the total mass is 50 + 4 × (4.8 + 3.85 + 3.85) = 100 kg.

use crate::error::{check_non_negative, check_positive, check_range, Error};
use crate::physics::spatial::{Mat3, OffsetKind, SpatialInertia, Vec3};
use crate::physics::terrain::Terrain;

/// Number of legs.
pub const N_LEGS: usize = 4;
/// Number of revolute joints (4 per leg).
pub const N_JOINTS: usize = 16;
/// Number of bodies: trunk + 4 per leg.
pub const N_BODIES: usize = 17;
/// Degrees of freedom: 6 for the floating base + 16 joints.
pub const N_DOF: usize = 22;
/// Contact point slots per foot: the 8 corners of the foot box; the other foot models
/// ([`FootModel`]) use some of them and disable the rest.
pub const FOOT_POINTS: usize = 8;
/// Number of contact points: 32 foot corners, 2 per knee, 8 trunk corners.
pub const N_CONTACTS: usize = N_LEGS * FOOT_POINTS + 2 * N_LEGS + 8;
/// Index of the first knee contact point.
pub const KNEE_POINTS_START: usize = N_LEGS * FOOT_POINTS;
/// Index of the first trunk contact point.
pub const TRUNK_POINTS_START: usize = KNEE_POINTS_START + 2 * N_LEGS;

/// Leg names in leg order.
pub const LEG_NAMES: [&str; N_LEGS] = ["fl", "fr", "hl", "hr"];
/// Joint kinds in chain order within a leg.
pub const JOINT_KINDS: [&str; 4] = ["hip1", "hip2", "knee", "ankle"];
/// The 16 joint names in the simulator's order; the URDF uses the same names.
pub const JOINT_NAMES: [&str; N_JOINTS] = [
    "fl_hip1", "fl_hip2", "fl_knee", "fl_ankle", "fr_hip1", "fr_hip2", "fr_knee", "fr_ankle",
    "hl_hip1", "hl_hip2", "hl_knee", "hl_ankle", "hr_hip1", "hr_hip2", "hr_knee", "hr_ankle",
];
/// The 17 body (URDF link) names in body order.
pub const BODY_NAMES: [&str; N_BODIES] = [
    "trunk", "fl_hip", "fl_thigh", "fl_shank", "fl_foot", "fr_hip", "fr_thigh", "fr_shank",
    "fr_foot", "hl_hip", "hl_thigh", "hl_shank", "hl_foot", "hr_hip", "hr_thigh", "hr_shank",
    "hr_foot",
];

/// Geometry and masses of the robot (Table 3.1). Lengths in m, masses in kg.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotParams {
    /// Trunk box (x length, y width, z height), m. Table 3.1: 1.2 × 0.6 × 0.15.
    pub trunk_size: [f64; 3],
    /// Trunk mass, kg. Table 3.1: 50.
    pub trunk_mass: f64,
    /// Thigh length (hip to knee), m. Table 3.1: 0.28.
    pub thigh_length: f64,
    /// Thigh mass, kg. Table 3.1: 4.8.
    pub thigh_mass: f64,
    /// Shank length (knee to ankle), m. Table 3.1: 0.27.
    pub shank_length: f64,
    /// Shank mass, kg. Table 3.1: 3.85.
    pub shank_mass: f64,
    /// Foot (ankle link) length, ankle to toe point, m. Table 3.1: 0.22.
    pub foot_length: f64,
    /// Foot mass, kg. Table 3.1: 3.85.
    pub foot_mass: f64,
    /// Thigh and shank cross-section (x thickness, y width), m. Table 3.1: 0.1 × 0.05.
    pub leg_section: [f64; 2],
    /// Foot cross-section (y width, z height), m. Table 3.1: 0.05 × 0.05 (height read as
    /// 0.05 m, see the module docs).
    pub foot_section: [f64; 2],
    /// Magnitudes of the hip position in the base frame (x, y, z), m; signs per leg as in the
    /// module docs. Default: the trunk's mid-plane corners (0.6, 0.3, 0).
    pub hip_offset: [f64; 3],
    /// Joint limits per joint kind (hip1, hip2, knee, ankle) as (lower, upper), rad.
    pub joint_limits: [[f64; 2]; 4],
}

impl RobotParams {
    /// The thesis robot (Table 3.1); the one source of its link lengths, which the leg
    /// inverse kinematics ([`crate::gait::ik::LegGeometry::THESIS`]) reads.
    pub const THESIS: RobotParams = RobotParams {
        trunk_size: [1.2, 0.6, 0.15],
        trunk_mass: 50.0,
        thigh_length: 0.28,
        thigh_mass: 4.8,
        shank_length: 0.27,
        shank_mass: 3.85,
        foot_length: 0.22,
        foot_mass: 3.85,
        leg_section: [0.1, 0.05],
        foot_section: [0.05, 0.05],
        hip_offset: [0.6, 0.3, 0.0],
        joint_limits: [[-0.6, 0.6], [-1.8, 1.8], [-0.1, 2.6], [-1.6, 1.6]],
    };
}

impl Default for RobotParams {
    /// [`RobotParams::THESIS`].
    fn default() -> Self {
        RobotParams::THESIS
    }
}

/// Which points of each foot meet the ground. The thesis draws the contact law on "a box
/// equipped with imaginary spring and dampers at its four corners" (§3.3, Fig. 3.8) and its
/// CPG places the "tip of toe" (§4.2); it does not say which points of its robot's feet carry
/// the springs. The foot is the ankle link of Table 3.1: 0.22 m from the ankle (its heel) to
/// the toe tip, 0.05 m wide and 0.05 m thick, its axis through the ankle.
///
/// Foot frame (the foot body's): origin on the ankle axis, x from heel to toe, y left, z up
/// at the zero posture; the sole is the face z = −0.025 m.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum FootModel {
    /// The 8 corners of the foot box: a rigid sole 0.22 × 0.05 m whose upper corners meet the
    /// ground only when the foot is upside down. In diagonal support the two soles span a
    /// support polygon ≈ ±0.07 m wide about the diagonal, and the stiff ankle servo and hip
    /// abduction pass tens of N·m of tipping moment to them.
    #[default]
    Box,
    /// The 4 corners of the sole, (0 or 0.22, ±0.025, −0.025) m: Fig. 3.8's box with springs
    /// at its four corners. The same support as [`FootModel::Box`] while the feet are upright.
    Sole,
    /// Two points on the sole's centre line, under the heel (0, 0, −0.025) m and under the toe
    /// (0.22, 0, −0.025) m: a blade foot with no width, so a foot passes no roll moment to
    /// the ground; the ankle still carries pitch moments along its length.
    Line,
    /// One point under the toe tip, (0.22, 0, −0.025) m: the point the CPG's toe references
    /// and the inverse kinematics place (§4.2, eqs. 3.1–3.15), the rubber toe of a point-foot
    /// quadruped. A foot passes no moment to the ground, so the support polygon in a trot's
    /// diagonal support is the line between the two toes.
    Point,
}

impl FootModel {
    /// Every foot model, with its keyword name.
    pub const ALL: [(&'static str, FootModel); 4] = [
        ("box", FootModel::Box),
        ("sole", FootModel::Sole),
        ("line", FootModel::Line),
        ("point", FootModel::Point),
    ];

    /// Its keyword name.
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, f)| *f == self)
            .expect("listed")
            .0
    }

    /// The foot model called `name`, if any.
    pub fn parse(name: &str) -> Option<FootModel> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|(_, f)| *f)
    }

    /// The contact point of foot slot `corner` (0–7, the box corner with x bit 0, y bit 1,
    /// z bit 2) for a foot of `length` (m) and half-width and half-height `(hy, hz)` (m), in
    /// the foot frame, or `None` where this foot model has no point in that slot.
    fn point(self, corner: usize, length: f64, (hy, hz): (f64, f64)) -> Option<Vec3> {
        let x = if corner & 1 == 0 { 0.0 } else { length };
        let y = if corner & 2 == 0 { -hy } else { hy };
        let z = if corner & 4 == 0 { -hz } else { hz };
        let sole = corner & 4 == 0;
        match self {
            FootModel::Box => Some(Vec3::new(x, y, z)),
            FootModel::Sole => sole.then(|| Vec3::new(x, y, z)),
            FootModel::Line => (corner < 2).then(|| Vec3::new(x, 0.0, -hz)),
            FootModel::Point => (corner == 1).then(|| Vec3::new(length, 0.0, -hz)),
        }
    }
}

/// Penalty ground-contact parameters (§3.3, eqs. 3.17–3.19), per contact point.
///
/// The thesis adapts K_z online (its ref. 65); quadgait uses a fixed K_z chosen so that the
/// standing robot sinks about 0.6 mm and a foot's contact mode (≈ 50 Hz) is resolved by the
/// default time step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactParams {
    /// K_z, vertical spring, N/m per point (eq. 3.17).
    pub stiffness: f64,
    /// B_z, vertical damper, N·s/m per point (eq. 3.17).
    pub damping: f64,
    /// B_xy, dimensionless friction coefficient scaling f_z (eq. 3.18).
    pub friction: f64,
    /// ε of eq. 3.18, m/s. Below this slip speed the friction acts as a viscous damper of
    /// coefficient ≈ B_xy f_z / ε; 0.1 m/s keeps its explicit integration at dt = 1 ms stable
    /// through landing impacts (f_z of several kN on a point). At 0.05 m/s a passive drop
    /// showed a growing, sign-flipping hip-abduction oscillation during the impact.
    pub friction_epsilon: f64,
    /// K_xy, horizontal anti-slip spring to the touchdown point, N/m per point (eq. 3.19).
    pub slip_stiffness: f64,
    /// Whether the tangential force of eq. 3.19 is capped at Coulomb's cone `B_xy f_z`, the
    /// anchor being dragged along so that the spring never holds more (stick–slip). Off (the
    /// thesis's eq. 3.19): the anchor spring holds any tangential load, so nothing ever slides
    /// farther than `f_xy / K_xy`, even on a slope steeper than the friction angle. On: a
    /// body on a slope steeper than `atan B_xy` slides at `g (sin θ − B_xy cos θ)`
    /// (`rust/tests/terrain.rs`).
    pub friction_cone: bool,
    /// Which points of each foot meet the ground ([`FootModel`]); default the box's corners.
    pub foot: FootModel,
}

impl Default for ContactParams {
    fn default() -> Self {
        ContactParams {
            stiffness: 1.0e5,
            damping: 500.0,
            friction: 0.8,
            friction_epsilon: 0.1,
            slip_stiffness: 5.0e4,
            friction_cone: false,
            foot: FootModel::Box,
        }
    }
}

/// Joint servo parameters: a PD position servo per joint with a torque limit, plus passive
/// joint friction and joint-limit stops.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServoParams {
    /// Proportional gain per joint kind (hip1, hip2, knee, ankle), N·m/rad.
    pub kp: [f64; 4],
    /// Derivative gain per joint kind, N·m·s/rad.
    pub kd: [f64; 4],
    /// Servo torque limit per joint kind, N·m: the PD torque is clipped to ±limit.
    pub torque_limit: [f64; 4],
    /// Passive viscous joint friction, N·m·s/rad, always present (servos on or off).
    pub joint_damping: f64,
    /// Stiffness of the joint-limit stop, N·m/rad, acting only beyond a limit.
    pub limit_stiffness: f64,
    /// Damping of the joint-limit stop, N·m·s/rad, acting only beyond a limit and never
    /// pulling the joint outwards.
    pub limit_damping: f64,
}

impl Default for ServoParams {
    fn default() -> Self {
        ServoParams {
            kp: [2000.0; 4],
            kd: [20.0; 4],
            torque_limit: [250.0; 4],
            joint_damping: 1.0,
            limit_stiffness: 2000.0,
            limit_damping: 20.0,
        }
    }
}

/// How the ankle (joint kind 3) is driven. The thesis gives every joint the same position
/// servo and says nothing of its actuators; its ankle keeps the foot's angle γ of eq. 3.13.
/// Each reading changes only the ankle's entry of [`ServoParams`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum AnkleDrive {
    /// The PD servo of every joint: kp 2000 N·m/rad, kd 20 N·m·s/rad, ±250 N·m. A flat
    /// foot then carries up to 490 N × 0.22 m ≈ 108 N·m of pitch moment in a trot's stance.
    #[default]
    Stiff,
    /// A series-elastic ankle a tenth as stiff, kp 200 N·m/rad and kd 20 √0.1 N·m·s/rad (the
    /// same damping ratio): the 108 N·m a loaded toe can carry deflects it by ≈ 0.5 rad, so
    /// the foot yields to tipping moments instead of carrying them.
    Compliant,
    /// The stiff servo behind an actuator sized for the foot alone: ±20 N·m. Swinging the
    /// 3.85 kg foot (≈ 0.062 kg·m² about the ankle, 4.2 N·m of gravity moment) through
    /// ±0.5 rad at 2.5 Hz needs ≈ 12 N·m, so 20 N·m places the foot in swing with a 1.6×
    /// margin but passes at most 20 N·m of tipping moment in stance.
    Limited,
    /// No actuator: kp = kd = 0, only the joint's passive damping; the foot pitches freely
    /// about the ankle (as the unactuated ankles of point- and ball-foot quadrupeds).
    Passive,
}

impl AnkleDrive {
    /// Every ankle drive, with its keyword name.
    pub const ALL: [(&'static str, AnkleDrive); 4] = [
        ("stiff", AnkleDrive::Stiff),
        ("compliant", AnkleDrive::Compliant),
        ("limited", AnkleDrive::Limited),
        ("passive", AnkleDrive::Passive),
    ];

    /// The ankle drive called `name`, if any.
    pub fn parse(name: &str) -> Option<AnkleDrive> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|(_, a)| *a)
    }

    /// Its keyword name.
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, a)| *a == self)
            .expect("listed")
            .0
    }

    /// `servo` with the ankle's gains and torque limit set by this drive (from the thesis
    /// servo's, [`ServoParams::default`]).
    pub fn apply(self, servo: &ServoParams) -> ServoParams {
        const ANKLE: usize = 3;
        let base = ServoParams::default();
        let mut s = *servo;
        let (kp, kd, limit) = match self {
            AnkleDrive::Stiff => (base.kp[ANKLE], base.kd[ANKLE], base.torque_limit[ANKLE]),
            AnkleDrive::Compliant => (
                0.1 * base.kp[ANKLE],
                0.1f64.sqrt() * base.kd[ANKLE],
                base.torque_limit[ANKLE],
            ),
            AnkleDrive::Limited => (base.kp[ANKLE], base.kd[ANKLE], 20.0),
            AnkleDrive::Passive => (0.0, 0.0, base.torque_limit[ANKLE]),
        };
        s.kp[ANKLE] = kp;
        s.kd[ANKLE] = kd;
        s.torque_limit[ANKLE] = limit;
        s
    }
}

/// The virtual walking aid of §5.4.1 (eq. 5.3): torsional spring-dampers on trunk roll,
/// pitch and yaw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AidParams {
    /// K_spring, N·m/rad. Thesis: 250 (printed as "N/m").
    pub stiffness: f64,
    /// K_damper, N·m·s/rad. Thesis: 1500 (printed as "Ns/m").
    pub damping: f64,
}

impl Default for AidParams {
    fn default() -> Self {
        AidParams {
            stiffness: 250.0,
            damping: 1500.0,
        }
    }
}

/// All parameters of a [`Model`].
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ModelParams {
    /// Geometry and masses.
    pub robot: RobotParams,
    /// Ground contact.
    pub contact: ContactParams,
    /// Joint servos.
    pub servo: ServoParams,
    /// Virtual walking aid.
    pub aid: AidParams,
    /// Integration settings.
    pub integrator: IntegratorParams,
}

/// Time integration settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IntegratorParams {
    /// Physics time step, s. Default 1 ms, chosen by the convergence test in
    /// `rust/tests/convergence.rs` (halving it changes the standing height by < 0.5 mm and a
    /// passive drop's rest pose by < 1 %).
    pub dt: f64,
    /// Gravitational acceleration magnitude, m/s², acting along world −z.
    pub gravity: f64,
}

impl Default for IntegratorParams {
    fn default() -> Self {
        IntegratorParams {
            dt: 1.0e-3,
            gravity: 9.81,
        }
    }
}

/// The immutable robot model (Pinocchio's `Model`): tree, inertias, limits, contact points and
/// parameters. Built once by [`Model::new`] (in [`crate::physics::stability`]); shared read-only by any number of states.
#[derive(Clone, Debug)]
pub struct Model {
    /// The parameters it was built from.
    pub params: ModelParams,
    /// Parent body of each body (`parent[0]` is unused: the trunk is the floating base).
    /// The bodies are numbered depth first (each body's subtree follows it: a leg's chain is
    /// contiguous), which the articulated-body pass's scratch relies on
    /// ([`crate::physics::dynamics::aba_at`]).
    pub parent: [usize; N_BODIES],
    /// Axis of each joint in its child body frame: 0 = x, 1 = y.
    pub joint_axis: [usize; N_JOINTS],
    /// Origin of each joint (= of its child body frame) in the parent body frame, m.
    pub joint_origin: [Vec3; N_JOINTS],
    /// Shape of each joint origin (lets the dynamics skip zero components).
    pub joint_offset_kind: [OffsetKind; N_JOINTS],
    /// Lower joint limits, rad.
    pub joint_lower: [f64; N_JOINTS],
    /// Upper joint limits, rad.
    pub joint_upper: [f64; N_JOINTS],
    /// Mass of each body, kg.
    pub mass: [f64; N_BODIES],
    /// Centre of mass of each body in its own frame, m.
    pub com: [Vec3; N_BODIES],
    /// Rotational inertia of each body about its centre of mass, body axes, kg·m².
    pub inertia_com: [Mat3; N_BODIES],
    /// Spatial inertia of each body in its own frame.
    pub inertia: [SpatialInertia; N_BODIES],
    /// Box of each body (centre in body frame, full size), m; the massless hip links have
    /// `None`. Used by the URDF and the renderer.
    pub geometry: [Option<(Vec3, Vec3)>; N_BODIES],
    /// Body carrying each contact point.
    pub contact_body: [usize; N_CONTACTS],
    /// Position of each contact point in its body frame, m. Order: for each leg its 8 foot
    /// corners, then two points per knee (front and back of the knee joint, leg order), then
    /// the 8 trunk corners. A disabled slot ([`Model::contact_enabled`]) keeps the box
    /// corner's position.
    pub contact_point: [Vec3; N_CONTACTS],
    /// Whether each contact point meets the ground: all but the foot slots the
    /// [`ContactParams::foot`] model leaves unused. A disabled point never touches.
    pub contact_enabled: [bool; N_CONTACTS],
    /// Total mass, kg.
    pub total_mass: f64,
    /// The ground the contacts act on (default: the thesis's plane z = 0). Set with
    /// [`Model::with_terrain`]; a height field is shared (`Arc`) by every clone.
    pub terrain: Terrain,
    /// Identity of the numbers above ([`Model::id`]).
    id: u64,
}

/// The next [`Model::id`].
static NEXT_MODEL_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

/// Sign of the hip x offset (+1 front, −1 hind) and y offset (+1 left, −1 right) of leg `l`.
pub fn leg_signs(l: usize) -> (f64, f64) {
    let sx = if l < 2 { 1.0 } else { -1.0 };
    let sy = if l.is_multiple_of(2) { 1.0 } else { -1.0 };
    (sx, sy)
}

fn box_inertia(mass: f64, size: &Vec3) -> Mat3 {
    let (x2, y2, z2) = (size.x * size.x, size.y * size.y, size.z * size.z);
    Mat3::from_diagonal(&Vec3::new(
        mass * (y2 + z2) / 12.0,
        mass * (x2 + z2) / 12.0,
        mass * (x2 + y2) / 12.0,
    ))
}

impl ModelParams {
    /// Each parameter against its own range (finite, positive, ...), without the stability
    /// check, which needs the built model.
    pub(crate) fn check_ranges(&self) -> Result<(), Error> {
        let r = &self.robot;
        for (i, v) in r.trunk_size.iter().enumerate() {
            check_positive(&format!("trunk_size[{i}]"), *v)?;
        }
        check_positive("trunk_mass", r.trunk_mass)?;
        check_positive("thigh_length", r.thigh_length)?;
        check_positive("thigh_mass", r.thigh_mass)?;
        check_positive("shank_length", r.shank_length)?;
        check_positive("shank_mass", r.shank_mass)?;
        check_positive("foot_length", r.foot_length)?;
        check_positive("foot_mass", r.foot_mass)?;
        for (i, v) in r
            .leg_section
            .iter()
            .chain(r.foot_section.iter())
            .enumerate()
        {
            check_positive(&format!("section[{i}]"), *v)?;
        }
        for (i, v) in r.hip_offset.iter().enumerate() {
            check_range(&format!("hip_offset[{i}]"), *v, -2.0, 2.0)?;
        }
        for (k, lim) in r.joint_limits.iter().enumerate() {
            let name = format!("joint_limits[{}]", JOINT_KINDS[k]);
            check_range(&name, lim[0], -std::f64::consts::PI, std::f64::consts::PI)?;
            check_range(&name, lim[1], lim[0], std::f64::consts::PI)?;
        }
        let c = &self.contact;
        check_positive("contact_stiffness", c.stiffness)?;
        check_non_negative("contact_damping", c.damping)?;
        check_non_negative("friction", c.friction)?;
        check_positive("friction_epsilon", c.friction_epsilon)?;
        check_non_negative("slip_stiffness", c.slip_stiffness)?;
        let s = &self.servo;
        for (k, kind) in JOINT_KINDS.iter().enumerate() {
            check_non_negative(&format!("kp[{kind}]"), s.kp[k])?;
            check_non_negative(&format!("kd[{kind}]"), s.kd[k])?;
            check_positive(&format!("torque_limit[{kind}]"), s.torque_limit[k])?;
        }
        check_non_negative("joint_damping", s.joint_damping)?;
        check_non_negative("limit_stiffness", s.limit_stiffness)?;
        check_non_negative("limit_damping", s.limit_damping)?;
        check_non_negative("aid_stiffness", self.aid.stiffness)?;
        check_non_negative("aid_damping", self.aid.damping)?;
        check_range("dt", self.integrator.dt, 1e-6, 0.01)?;
        check_non_negative("gravity", self.integrator.gravity)?;
        Ok(())
    }
}

impl Model {
    /// The tree, masses and contact points of `params`, each parameter checked against its
    /// own range but not yet the springs and dampers against `dt`: the checked constructor
    /// [`Model::new`] (with [`ModelParams::validate`]) lives beside that check in
    /// [`crate::physics::stability`], which reads the assembled model.
    pub(crate) fn assemble(params: ModelParams) -> Result<Model, Error> {
        params.check_ranges()?;
        let r = &params.robot;
        let mut parent = [0usize; N_BODIES];
        let mut joint_axis = [0usize; N_JOINTS];
        let mut joint_origin = [Vec3::zeros(); N_JOINTS];
        let mut joint_lower = [0.0; N_JOINTS];
        let mut joint_upper = [0.0; N_JOINTS];
        let mut mass = [0.0; N_BODIES];
        let mut com = [Vec3::zeros(); N_BODIES];
        let mut inertia_com = [Mat3::zeros(); N_BODIES];
        let mut geometry = [None; N_BODIES];

        let trunk = Vec3::from(r.trunk_size);
        mass[0] = r.trunk_mass;
        inertia_com[0] = box_inertia(r.trunk_mass, &trunk);
        geometry[0] = Some((Vec3::zeros(), trunk));

        let thigh_box = Vec3::new(r.leg_section[0], r.leg_section[1], r.thigh_length);
        let shank_box = Vec3::new(r.leg_section[0], r.leg_section[1], r.shank_length);
        let foot_box = Vec3::new(r.foot_length, r.foot_section[0], r.foot_section[1]);
        for l in 0..N_LEGS {
            let (sx, sy) = leg_signs(l);
            let j = 4 * l;
            let b = j + 1;
            parent[b] = 0;
            parent[b + 1] = b;
            parent[b + 2] = b + 1;
            parent[b + 3] = b + 2;
            joint_axis[j..j + 4].copy_from_slice(&[0, 1, 1, 1]);
            joint_origin[j] =
                Vec3::new(sx * r.hip_offset[0], sy * r.hip_offset[1], r.hip_offset[2]);
            joint_origin[j + 1] = Vec3::zeros();
            joint_origin[j + 2] = Vec3::new(0.0, 0.0, -r.thigh_length);
            joint_origin[j + 3] = Vec3::new(0.0, 0.0, -r.shank_length);
            for k in 0..4 {
                joint_lower[j + k] = r.joint_limits[k][0];
                joint_upper[j + k] = r.joint_limits[k][1];
            }
            let links = [
                (
                    b + 1,
                    r.thigh_mass,
                    Vec3::new(0.0, 0.0, -0.5 * r.thigh_length),
                    thigh_box,
                ),
                (
                    b + 2,
                    r.shank_mass,
                    Vec3::new(0.0, 0.0, -0.5 * r.shank_length),
                    shank_box,
                ),
                (
                    b + 3,
                    r.foot_mass,
                    Vec3::new(0.5 * r.foot_length, 0.0, 0.0),
                    foot_box,
                ),
            ];
            for (body, m, c, size) in links {
                mass[body] = m;
                com[body] = c;
                inertia_com[body] = box_inertia(m, &size);
                geometry[body] = Some((c, size));
            }
        }
        let mut inertia = [SpatialInertia::zero(); N_BODIES];
        for i in 0..N_BODIES {
            inertia[i] = SpatialInertia::rigid(mass[i], &com[i], &inertia_com[i]);
        }

        let mut contact_body = [0usize; N_CONTACTS];
        let mut contact_point = [Vec3::zeros(); N_CONTACTS];
        let mut contact_enabled = [true; N_CONTACTS];
        let half = (0.5 * r.foot_section[0], 0.5 * r.foot_section[1]);
        for l in 0..N_LEGS {
            let foot = 4 * l + 4;
            for corner in 0..FOOT_POINTS {
                let i = FOOT_POINTS * l + corner;
                contact_body[i] = foot;
                let point = params.contact.foot.point(corner, r.foot_length, half);
                contact_enabled[i] = point.is_some();
                contact_point[i] = point.unwrap_or_else(|| {
                    FootModel::Box
                        .point(corner, r.foot_length, half)
                        .expect("the box has every corner")
                });
            }
            let shank = 4 * l + 3;
            for (s, sign) in [1.0, -1.0].iter().enumerate() {
                contact_body[KNEE_POINTS_START + 2 * l + s] = shank;
                contact_point[KNEE_POINTS_START + 2 * l + s] =
                    Vec3::new(sign * 0.5 * r.leg_section[0], 0.0, 0.0);
            }
        }
        for corner in 0..8 {
            let sx = if corner & 1 == 0 { -0.5 } else { 0.5 };
            let sy = if corner & 2 == 0 { -0.5 } else { 0.5 };
            let sz = if corner & 4 == 0 { -0.5 } else { 0.5 };
            contact_body[TRUNK_POINTS_START + corner] = 0;
            contact_point[TRUNK_POINTS_START + corner] =
                Vec3::new(sx * trunk.x, sy * trunk.y, sz * trunk.z);
        }
        debug_assert!(
            (1..N_BODIES).all(|i| {
                let mut a = i - 1;
                while a != parent[i] && a != 0 {
                    a = parent[a];
                }
                a == parent[i]
            }),
            "bodies numbered depth first"
        );
        let total_mass = mass.iter().sum();
        let joint_offset_kind = joint_origin.map(|t| OffsetKind::of(&t));
        let model = Model {
            params,
            parent,
            joint_axis,
            joint_origin,
            joint_offset_kind,
            joint_lower,
            joint_upper,
            mass,
            com,
            inertia_com,
            inertia,
            geometry,
            contact_body,
            contact_point,
            contact_enabled,
            total_mass,
            terrain: Terrain::Plane,
            id: NEXT_MODEL_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
        };
        Ok(model)
    }

    /// The same model on `terrain` instead of its current ground.
    pub fn with_terrain(mut self, terrain: Terrain) -> Model {
        self.terrain = terrain;
        self
    }

    /// Identity of this model's numbers: new at every construction, the same in every clone.
    /// A model's numbers are fixed once built (a change is a new [`Model::new`]), so what is
    /// derived from them can be cached by it (the leg lanes' gathered coefficients,
    /// [`crate::physics::legs`]); the terrain is not part of it.
    #[inline]
    pub fn id(&self) -> u64 {
        self.id
    }

    /// Joint kind index (0 hip1, 1 hip2, 2 knee, 3 ankle) of joint `j`.
    #[inline]
    pub fn joint_kind(j: usize) -> usize {
        j % 4
    }

    /// Time step, s.
    #[inline]
    pub fn dt(&self) -> f64 {
        self.params.integrator.dt
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn total_mass_is_100_kg() {
        let m = Model::thesis();
        assert!((m.total_mass - 100.0).abs() < 1e-12);
    }

    #[test]
    fn invalid_parameters_are_named() {
        let mut p = ModelParams::default();
        p.robot.thigh_mass = -1.0;
        let e = Model::new(p).unwrap_err().to_string();
        assert!(e.contains("thigh_mass"), "{e}");
        let mut p = ModelParams::default();
        p.integrator.dt = f64::NAN;
        assert!(Model::new(p).unwrap_err().to_string().contains("dt"));
    }
}
