//! URDF export of exactly the simulated model: same frames, inertias, joint axes and limits,
//! with each link's box as visual and collision geometry (the foot boxes are the contact
//! geometry: their 8 corners are the foot contact points).

use std::fmt::Write;

use crate::physics::model::{Model, BODY_NAMES, JOINT_NAMES};
use crate::physics::spatial::Vec3;

fn xyz(v: &Vec3) -> String {
    format!("{:.17e} {:.17e} {:.17e}", v.x, v.y, v.z)
}

/// The URDF (XML string) of `model`. The trunk is the root link; a floating base is not a URDF
/// joint, so loaders add it (e.g. Pinocchio's `JointModelFreeFlyer`). Joint and link names are
/// [`JOINT_NAMES`] and [`BODY_NAMES`]; numbers are written with 17 significant digits so that
/// a loader reproduces the model to round-off.
pub fn robot_urdf(model: &Model) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    let _ = writeln!(s, "<robot name=\"quadgait\">");
    let _ = writeln!(
        s,
        "  <material name=\"grey\"><color rgba=\"0.6 0.6 0.65 1\"/></material>"
    );
    for (b, name) in BODY_NAMES.iter().enumerate() {
        let _ = writeln!(s, "  <link name=\"{name}\">");
        if model.mass[b] > 0.0 {
            let i = &model.inertia_com[b];
            let _ = writeln!(
                s,
                "    <inertial><origin xyz=\"{}\" rpy=\"0 0 0\"/><mass value=\"{:.17e}\"/>\
                 <inertia ixx=\"{:.17e}\" ixy=\"{:.17e}\" ixz=\"{:.17e}\" iyy=\"{:.17e}\" \
                 iyz=\"{:.17e}\" izz=\"{:.17e}\"/></inertial>",
                xyz(&model.com[b]),
                model.mass[b],
                i[(0, 0)],
                i[(0, 1)],
                i[(0, 2)],
                i[(1, 1)],
                i[(1, 2)],
                i[(2, 2)]
            );
        }
        if let Some((center, size)) = &model.geometry[b] {
            for tag in ["visual", "collision"] {
                let material = if tag == "visual" {
                    "<material name=\"grey\"/>"
                } else {
                    ""
                };
                let _ = writeln!(
                    s,
                    "    <{tag}><origin xyz=\"{}\" rpy=\"0 0 0\"/><geometry><box size=\"{}\"/>\
                     </geometry>{material}</{tag}>",
                    xyz(center),
                    xyz(size)
                );
            }
        }
        let _ = writeln!(s, "  </link>");
    }
    let s_lim = &model.params.servo;
    for (j, name) in JOINT_NAMES.iter().enumerate() {
        let child = j + 1;
        let parent = model.parent[child];
        let axis = if model.joint_axis[j] == 0 {
            "1 0 0"
        } else {
            "0 1 0"
        };
        let _ = writeln!(
            s,
            "  <joint name=\"{name}\" type=\"revolute\"><parent link=\"{}\"/><child link=\"{}\"/>\
             <origin xyz=\"{}\" rpy=\"0 0 0\"/><axis xyz=\"{axis}\"/>\
             <limit lower=\"{:.17e}\" upper=\"{:.17e}\" effort=\"{:.17e}\" velocity=\"30\"/>\
             <dynamics damping=\"{:.17e}\"/></joint>",
            BODY_NAMES[parent],
            BODY_NAMES[child],
            xyz(&model.joint_origin[j]),
            model.joint_lower[j],
            model.joint_upper[j],
            s_lim.torque_limit[Model::joint_kind(j)],
            s_lim.joint_damping
        );
    }
    let _ = writeln!(s, "</robot>");
    s
}
