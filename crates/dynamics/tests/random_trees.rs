//! Property tests on random kinematic trees written as URDF text: branches, revolute / continuous / prismatic /
//! fixed joints (fixed ones exercise the lumping), non-normalised axes, origins with rpy, physically consistent
//! inertias rotated twice (a full tensor `R_t diag Rᵀ_t` written in the file *and* an `<inertial><origin rpy>`),
//! massless links. Each tree is checked against a forward kinematics written here from the URDF text's own
//! numbers, against finite differences, against a mass matrix summed over the URDF links, and for the algorithms'
//! mutual identities. Then three fixed-model tests: fixed-joint lumping against a hand-merged URDF, inertial rpy
//! against an explicitly rotated tensor, and the q order of a tree.

mod common;

use common::*;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use proptest::prelude::*;
use taskspace_dynamics::{self as dynamics, Data, Model, ReferenceFrame};

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Revolute,
    Continuous,
    Prismatic,
    Fixed,
}

impl Kind {
    fn urdf(self) -> &'static str {
        match self {
            Kind::Revolute => "revolute",
            Kind::Continuous => "continuous",
            Kind::Prismatic => "prismatic",
            Kind::Fixed => "fixed",
        }
    }
}

/// A link's inertial: the file states the tensor `R(tensor_rpy) diag(principal) R(tensor_rpy)ᵀ` in an inertial
/// frame rotated by `origin_rpy`. `principal = m (b + c, a + c, a + b)` with a, b, c > 0, the moments of some mass
/// distribution, so the triangle inequality holds.
#[derive(Clone, Debug)]
struct Body {
    mass: f64,
    com: [f64; 3],
    origin_rpy: [f64; 3],
    tensor_rpy: [f64; 3],
    principal: [f64; 3],
}

impl Body {
    /// The tensor as written in the file.
    fn tensor(&self) -> Matrix3<f64> {
        let r = rpy_matrix(self.tensor_rpy);
        r * Matrix3::from_diagonal(&Vector3::from(self.principal)) * r.transpose()
    }

    /// Inertia about the COM in link axes.
    fn in_link(&self) -> Matrix3<f64> {
        let r = rpy_matrix(self.origin_rpy);
        r * self.tensor() * r.transpose()
    }

    fn urdf(&self) -> String {
        format!(
            r#"<inertial><origin xyz="{}" rpy="{}"/><mass value="{}"/><inertia {}/></inertial>"#,
            triple(self.com),
            triple(self.origin_rpy),
            self.mass,
            inertia_attrs(&self.tensor())
        )
    }
}

/// Link k + 1 of a tree, hanging from link `parent.index(k + 1)` by `kind`.
#[derive(Clone, Debug)]
struct LinkSpec {
    parent: prop::sample::Index,
    kind: Kind,
    axis: [f64; 3],
    xyz: [f64; 3],
    rpy: [f64; 3],
    limits: (f64, f64),
    continuous_limit: bool,
    body: Option<Body>,
}

#[derive(Clone, Debug)]
struct Tree {
    root_body: Option<Body>,
    links: Vec<LinkSpec>,
}

impl Tree {
    fn parent(&self, link: usize) -> usize {
        self.links[link - 1].parent.index(link)
    }

    fn spec(&self, link: usize) -> &LinkSpec {
        &self.links[link - 1]
    }

    fn body(&self, link: usize) -> Option<&Body> {
        if link == 0 {
            self.root_body.as_ref()
        } else {
            self.spec(link).body.as_ref()
        }
    }

    fn len(&self) -> usize {
        self.links.len() + 1
    }

    fn urdf(&self) -> String {
        let mut s = String::from("<?xml version=\"1.0\"?>\n<robot name=\"random_tree\">\n");
        for k in 0..self.len() {
            match self.body(k) {
                Some(b) => s += &format!("  <link name=\"link{k}\">{}</link>\n", b.urdf()),
                None => s += &format!("  <link name=\"link{k}\"/>\n"),
            }
        }
        for k in 1..self.len() {
            let l = self.spec(k);
            s += &format!(
                "  <joint name=\"joint{k}\" type=\"{}\"><parent link=\"link{}\"/><child link=\"link{k}\"/>\
                 <origin xyz=\"{}\" rpy=\"{}\"/><axis xyz=\"{}\"/>",
                l.kind.urdf(),
                self.parent(k),
                triple(l.xyz),
                triple(l.rpy),
                triple(l.axis)
            );
            match l.kind {
                Kind::Revolute | Kind::Prismatic => {
                    s += &format!(
                        "<limit lower=\"{}\" upper=\"{}\" effort=\"50\" velocity=\"3\"/>",
                        l.limits.0, l.limits.1
                    )
                }
                Kind::Continuous if l.continuous_limit => s += "<limit effort=\"50\" velocity=\"3\"/>",
                _ => {}
            }
            s += "</joint>\n";
        }
        s + "</robot>\n"
    }

    /// World placement (R, p) of every link, computed here from the spec: `X_k = X_parent · origin_k · X_J(q_k)`.
    fn forward_kinematics(&self, model: &Model, q: &[f64]) -> Vec<(Matrix3<f64>, Vector3<f64>)> {
        let mut x = vec![(Matrix3::identity(), Vector3::zeros()); self.len()];
        for k in 1..self.len() {
            let l = self.spec(k);
            let (rp, pp) = x[self.parent(k)];
            let (mut r, mut p) = (rp * rpy_matrix(l.rpy), rp * Vector3::from(l.xyz) + pp);
            let axis = Vector3::from(l.axis).normalize();
            match l.kind {
                Kind::Fixed => {}
                Kind::Revolute | Kind::Continuous => r *= axis_angle(&axis, q[joint_index(model, k)]),
                Kind::Prismatic => p += r * axis * q[joint_index(model, k)],
            }
            x[k] = (r, p);
        }
        x
    }
}

fn joint_index(model: &Model, link: usize) -> usize {
    model.joint_index(&format!("joint{link}")).expect("movable joint in the model")
}

fn vec3(r: f64) -> impl Strategy<Value = [f64; 3]> {
    [-r..r, -r..r, -r..r]
}

fn body() -> impl Strategy<Value = Body> {
    use std::f64::consts::PI;
    (0.1..5.0f64, vec3(0.2), vec3(PI), vec3(PI), [1e-3..0.05f64, 1e-3..0.05, 1e-3..0.05]).prop_map(
        |(mass, com, origin_rpy, tensor_rpy, [a, b, c])| Body {
            mass,
            com,
            origin_rpy,
            tensor_rpy,
            principal: [mass * (b + c), mass * (a + c), mass * (a + b)],
        },
    )
}

fn link_spec() -> impl Strategy<Value = LinkSpec> {
    use std::f64::consts::PI;
    let kind = prop_oneof![Just(Kind::Revolute), Just(Kind::Continuous), Just(Kind::Prismatic), Just(Kind::Fixed)];
    let axis = (vec3(1.0), 0.1..3.0f64).prop_map(|(mut a, scale)| {
        if (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt() < 0.2 {
            a[0] += 1.0;
        }
        a.map(|x| x * scale) // deliberately not unit length
    });
    (
        any::<prop::sample::Index>(),
        kind,
        axis,
        vec3(0.5),
        vec3(PI),
        (0.05..1.0f64, 0.05..1.0f64),
        any::<bool>(),
        body(),
        prop::option::weighted(0.6, body()),
    )
        .prop_map(|(parent, kind, axis, xyz, rpy, (lo, hi), continuous_limit, movable_body, fixed_body)| {
            let scale = if kind == Kind::Prismatic { 0.5 } else { 3.0 };
            LinkSpec {
                parent,
                kind,
                axis,
                xyz,
                rpy,
                limits: (-lo * scale, hi * scale),
                continuous_limit,
                // A body moved by a joint has mass and a positive-definite inertia, so that M(q) is positive
                // definite; links fixed to another may be massless (no <inertial>).
                body: if kind == Kind::Fixed { fixed_body } else { Some(movable_body) },
            }
        })
}

fn tree() -> impl Strategy<Value = Tree> {
    (prop::option::of(body()), prop::collection::vec(link_spec(), 1..8))
        .prop_map(|(root_body, links)| Tree { root_body, links })
}

/// The link frames' and the spec's placements agree, and so do frame Jacobians (world-aligned and point) with
/// central differences of the spec's forward kinematics.
fn check_kinematics(tree: &Tree, model: &Model, data: &mut Data, q: &[f64], tag: &str) {
    let h = 1e-6;
    let n = model.nv();
    let x = tree.forward_kinematics(model, q);
    let fk = |q: &[f64]| tree.forward_kinematics(model, q);
    let offset = Vector3::new(0.1, -0.2, 0.05);
    for (k, (rk, pk)) in x.iter().enumerate() {
        let id = model.frame_id(&format!("link{k}")).unwrap();
        let placement = pose(model, data, q, id);
        assert_close(&format!("{tag}: R of link{k}"), placement.rot.as_slice(), rk.as_slice(), 1e-12);
        assert_close(&format!("{tag}: p of link{k}"), placement.trans.as_slice(), pk.as_slice(), 1e-12);
        let mut fd = DMatrix::zeros(6, n);
        for i in 0..n {
            let (plus, minus) = (fk(&axpy(q, h, &unit(n, i)))[k], fk(&axpy(q, -h, &unit(n, i)))[k]);
            let lin = (plus.0 * offset + plus.1 - minus.0 * offset - minus.1) / (2.0 * h);
            let ang = vee_skew(&(plus.0 * minus.0.transpose())) / (2.0 * h);
            fd.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
            fd.fixed_view_mut::<3, 1>(3, i).copy_from(&ang);
        }
        let j = dynamics::frame_jacobian(model, data, q, id, ReferenceFrame::LocalWorldAligned).unwrap().clone();
        let pj = dynamics::point_jacobian(model, data, q, id, &offset).unwrap().clone();
        // The frame Jacobian is at the origin: shift the finite-difference linear rows back from the offset point.
        let mut fd_origin = fd.clone();
        for i in 0..n {
            let w = Vector3::new(fd[(3, i)], fd[(4, i)], fd[(5, i)]);
            let shift = w.cross(&(rk * offset));
            for r in 0..3 {
                fd_origin[(r, i)] -= shift[r];
            }
        }
        assert_close_matrix(&format!("{tag}: J_lwa of link{k}"), &j, &fd_origin, 1e-8);
        assert_close_matrix(&format!("{tag}: point J of link{k}"), &pj, &fd.rows(0, 3).clone_owned(), 1e-8);
    }
}

/// `M = Σ_links m Jcᵀ Jc + Jωᵀ I_world Jω` over the URDF links of the spec (not the lumped bodies).
fn mass_matrix_from_links(tree: &Tree, model: &Model, data: &mut Data, q: &[f64]) -> DMatrix<f64> {
    let n = model.nv();
    let x = tree.forward_kinematics(model, q);
    let mut m = DMatrix::zeros(n, n);
    for (k, (rk, _)) in x.iter().enumerate() {
        let Some(b) = tree.body(k) else { continue };
        let id = model.frame_id(&format!("link{k}")).unwrap();
        let jc = dynamics::point_jacobian(model, data, q, id, &Vector3::from(b.com)).unwrap().clone();
        let jw = dynamics::frame_jacobian(model, data, q, id, ReferenceFrame::LocalWorldAligned)
            .unwrap()
            .rows(3, 3)
            .clone_owned();
        let iw = rk * b.in_link() * rk.transpose();
        m += jc.transpose() * &jc * b.mass + jw.transpose() * DMatrix::from_fn(3, 3, |r, c| iw[(r, c)]) * jw;
    }
    m
}

fn check_dynamics(tree: &Tree, model: &Model, data: &mut Data, q: &[f64], v: &[f64], a: &[f64], tag: &str) {
    let n = model.nv();
    let zero = vec![0.0; n];
    let m = dynamics::crba(model, data, q).unwrap().clone();
    assert_close_matrix(&format!("{tag}: M vs links"), &m, &mass_matrix_from_links(tree, model, data, q), 1e-11);
    // Symmetric positive definite.
    assert_close_matrix(&format!("{tag}: M symmetric"), &m, &m.transpose(), 1e-14);
    if n > 0 {
        let eig = m.clone().symmetric_eigen().eigenvalues;
        assert!(eig.min() > 0.0, "{tag}: M not positive definite, eigenvalues {eig}");
    }
    // CRBA columns from RNEA.
    let g = dynamics::gravity(model, data, q).unwrap().clone();
    assert_close(&format!("{tag}: g"), g.as_slice(), dynamics::rnea(model, data, q, &zero, &zero).unwrap().as_slice(), 1e-12);
    for i in 0..n {
        let col = dynamics::rnea(model, data, q, &zero, &unit(n, i)).unwrap() - &g;
        assert_close(&format!("{tag}: M column {i}"), col.as_slice(), m.column(i).as_slice(), 1e-12);
    }
    // ABA and forward dynamics invert RNEA.
    let tau = dynamics::rnea(model, data, q, v, a).unwrap().clone();
    let qdd = dynamics::aba(model, data, q, v, tau.as_slice()).unwrap().clone();
    assert_close(&format!("{tag}: aba(rnea(a))"), qdd.as_slice(), a, 1e-8);
    let qdd = dynamics::forward_dynamics(model, data, q, v, tau.as_slice()).unwrap().clone();
    assert_close(&format!("{tag}: forward_dynamics(rnea(a))"), qdd.as_slice(), a, 1e-8);
    let minv = dynamics::minverse(model, data, q).unwrap().clone();
    assert_close_matrix(&format!("{tag}: M Minv"), &(&m * minv), &DMatrix::identity(n, n), 1e-9);
    // Coriolis: C v + g = nle, Ṁ = C + Cᵀ.
    let nle = dynamics::nle(model, data, q, v).unwrap().clone();
    let c = dynamics::coriolis_matrix(model, data, q, v).unwrap().clone();
    let cv_g = &c * DVector::from_column_slice(v) + &g;
    assert_close(&format!("{tag}: C v + g"), cv_g.as_slice(), nle.as_slice(), 1e-12);
    let h = 1e-5;
    let mp = dynamics::crba(model, data, &axpy(q, h, v)).unwrap().clone();
    let mm = dynamics::crba(model, data, &axpy(q, -h, v)).unwrap().clone();
    let mdot = (mp - mm) / (2.0 * h);
    assert_close_matrix(&format!("{tag}: Ṁ = C + Cᵀ"), &(&c + c.transpose()), &mdot, 1e-7);
    // Kinetic energy.
    let vv = DVector::from_column_slice(v);
    let t = dynamics::kinetic_energy(model, data, q, v).unwrap();
    let want = 0.5 * vv.dot(&(&m * &vv));
    assert!((t - want).abs() <= 1e-12 * (1.0 + want), "{tag}: T = {t}, ½ vᵀ M v = {want}");
    // J̇ q̇ of every link against d/dt (J(q + t v) v).
    for k in 0..tree.len() {
        let id = model.frame_id(&format!("link{k}")).unwrap();
        let acc = dynamics::frame_classical_acceleration(model, data, q, v, id).unwrap();
        let mut jv = |s: f64| {
            dynamics::frame_jacobian(model, data, &axpy(q, s, v), id, ReferenceFrame::LocalWorldAligned).unwrap() * &vv
        };
        let fd = (jv(h) - jv(-h)) / (2.0 * h);
        let got = [acc.lin.as_slice(), acc.ang.as_slice()].concat();
        assert_close(&format!("{tag}: J̇ q̇ of link{k}"), &got, fd.as_slice(), 1e-7);
    }
}

/// The structure: one joint per movable URDF joint; q order is a depth-first pre-order (parents first, each
/// subtree contiguous); each link frame sits on its nearest movable ancestor; masses add up.
fn check_structure(tree: &Tree, model: &Model, tag: &str) {
    let movable: Vec<usize> = (1..tree.len()).filter(|&k| tree.spec(k).kind != Kind::Fixed).collect();
    assert_eq!(model.nv(), movable.len(), "{tag}: nv");
    // The q order: a depth-first pre-order walk of the links, each link's child joints in file order (the file
    // lists joint k before joint k + 1), movable joints only.
    let mut expected = Vec::new();
    let mut stack = vec![0];
    while let Some(l) = stack.pop() {
        if l != 0 && tree.spec(l).kind != Kind::Fixed {
            expected.push(format!("joint{l}"));
        }
        stack.extend((1..tree.len()).rev().filter(|&k| tree.parent(k) == l));
    }
    assert_eq!(model.joint_names(), expected, "{tag}: q order");
    let joints = model.joints();
    for (i, j) in joints.iter().enumerate() {
        if let Some(p) = j.parent {
            assert!(p < i, "{tag}: joint {i} has parent {p}");
        }
        // Pre-order: the subtree of i is i + 1 .. i + size(i), contiguous.
        let in_subtree = |mut k: usize| loop {
            if k == i {
                return true;
            }
            match joints[k].parent {
                Some(p) => k = p,
                None => return false,
            }
        };
        let size = (i..joints.len()).filter(|&k| in_subtree(k)).count();
        assert!((i..i + size).all(in_subtree), "{tag}: subtree of joint {i} is not contiguous");
    }
    for k in 0..tree.len() {
        // Nearest movable ancestor (or self).
        let mut l = k;
        while l != 0 && tree.spec(l).kind == Kind::Fixed {
            l = tree.parent(l);
        }
        let want = (l != 0).then(|| joint_index(model, l));
        let frame = model.frame(model.frame_id(&format!("link{k}")).unwrap());
        assert_eq!(frame.joint, want, "{tag}: body of link{k}");
    }
    let total: f64 = (0..tree.len()).filter_map(|k| tree.body(k)).map(|b| b.mass).sum();
    assert!((model.total_mass() - total).abs() < 1e-12 * (1.0 + total), "{tag}: total mass");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_trees_satisfy_the_identities(tree in tree(), seed in any::<u64>()) {
        let urdf = tree.urdf();
        let model = Model::from_urdf_str(&urdf).unwrap_or_else(|e| panic!("{e}\n{urdf}"));
        check_structure(&tree, &model, "structure");
        let mut data = Data::new(&model);
        let mut rng = rng(seed);
        for s in 0..2 {
            let (q, v, a) = random_state(&model, &mut rng);
            let tag = format!("state {s}, q = {q:?}, v = {v:?}");
            check_kinematics(&tree, &model, &mut data, &q, &tag);
            check_dynamics(&tree, &model, &mut data, &q, &v, &a, &tag);
            check_all_terms(&model, &q, &v, &tag);
        }
    }
}

// ---------------------------------------------------------------------------------------------------------------
// Fixed models.

const L1_MASS: f64 = 2.0;
const L1_COM: [f64; 3] = [0.05, 0.02, 0.1];
const L1_RPY: [f64; 3] = [0.3, 0.5, -0.2];
const L1_TENSOR: [[f64; 3]; 3] = [[0.03, 0.002, -0.001], [0.002, 0.025, 0.003], [-0.001, 0.003, 0.02]];
const TOOL_MASS: f64 = 0.8;
const TOOL_COM: [f64; 3] = [0.03, -0.04, 0.05];
const TOOL_RPY: [f64; 3] = [-0.4, 0.2, 0.9];
const TOOL_PRINCIPAL: [f64; 3] = [0.004, 0.006, 0.008];
const FIXED_XYZ: [f64; 3] = [0.2, -0.1, 0.15];
const FIXED_RPY: [f64; 3] = [0.7, -0.3, 1.1];
const J2_XYZ: [f64; 3] = [0.1, 0.1, 0.2];
const J2_RPY: [f64; 3] = [0.1, 0.2, 0.3];

fn matrix3(rows: [[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|r, c| rows[r][c])
}

fn inertial(mass: f64, com: [f64; 3], rpy: [f64; 3], tensor: &Matrix3<f64>) -> String {
    format!(
        r#"<inertial><origin xyz="{}" rpy="{}"/><mass value="{mass}"/><inertia {}/></inertial>"#,
        triple(com),
        triple(rpy),
        inertia_attrs(tensor)
    )
}

const BASE: &str = r#"<link name="base"><inertial><mass value="3"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>"#;
const L2: &str = r#"<link name="l2"><inertial><origin xyz="0.1 0 -0.05" rpy="0.2 0 0.1"/><mass value="1.2"/><inertia ixx="0.01" ixy="0.001" ixz="0" iyy="0.012" iyz="-0.002" izz="0.009"/></inertial></link>"#;
const L3: &str = r#"<link name="l3"><inertial><origin xyz="0 0.05 0.1"/><mass value="0.7"/><inertia ixx="0.004" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.006"/></inertial></link>"#;
const J1: &str = r#"<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0.1 0 0.3" rpy="0.2 -0.1 0.4"/><axis xyz="0.3 0.2 1"/><limit lower="-2" upper="2" effort="10" velocity="1"/></joint>"#;
const J3: &str = r#"<joint name="j3" type="prismatic"><parent link="l1"/><child link="l3"/><origin xyz="-0.1 0.2 0" rpy="0 0.5 0"/><axis xyz="0 1 1"/><limit lower="-0.3" upper="0.3" effort="10" velocity="1"/></joint>"#;

fn j2(parent: &str, xyz: [f64; 3], rpy: [f64; 3]) -> String {
    format!(
        r#"<joint name="j2" type="continuous"><parent link="{parent}"/><child link="l2"/><origin xyz="{}" rpy="{}"/><axis xyz="1 0.5 0"/></joint>"#,
        triple(xyz),
        triple(rpy)
    )
}

/// l1 carries, through the fixed joint `jf`, a `tool` link with its own inertial and with the continuous joint j2
/// below it; j3 is a sibling branch on l1.
fn with_fixed_link() -> String {
    let tool_tensor = Matrix3::from_diagonal(&Vector3::from(TOOL_PRINCIPAL));
    format!(
        "<robot name=\"lumping\">{BASE}<link name=\"l1\">{}</link><link name=\"tool\">{}</link>{L2}{L3}{J1}\
         <joint name=\"jf\" type=\"fixed\"><parent link=\"l1\"/><child link=\"tool\"/><origin xyz=\"{}\" rpy=\"{}\"/></joint>\
         {}{J3}</robot>",
        inertial(L1_MASS, L1_COM, L1_RPY, &matrix3(L1_TENSOR)),
        inertial(TOOL_MASS, TOOL_COM, TOOL_RPY, &tool_tensor),
        triple(FIXED_XYZ),
        triple(FIXED_RPY),
        j2("tool", J2_XYZ, J2_RPY),
    )
}

/// The same robot with the tool merged into l1 by hand: total mass, combined COM, the parallel-axis sum of the
/// two inertias about it (link axes), and j2's origin composed with jf's.
fn merged_by_hand() -> (String, f64, Vector3<f64>, Matrix3<f64>) {
    let r1 = rpy_matrix(L1_RPY);
    let i1 = r1 * matrix3(L1_TENSOR) * r1.transpose();
    let c1 = Vector3::from(L1_COM);
    let (rf, pf) = (rpy_matrix(FIXED_RPY), Vector3::from(FIXED_XYZ));
    let rt = rf * rpy_matrix(TOOL_RPY);
    let i2 = rt * Matrix3::from_diagonal(&Vector3::from(TOOL_PRINCIPAL)) * rt.transpose();
    let c2 = rf * Vector3::from(TOOL_COM) + pf;
    let mass = L1_MASS + TOOL_MASS;
    let com = (c1 * L1_MASS + c2 * TOOL_MASS) / mass;
    let shift = |d: Vector3<f64>, m: f64| (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * m;
    let inertia = i1 + shift(c1 - com, L1_MASS) + i2 + shift(c2 - com, TOOL_MASS);
    // j2 in l1: X_jf · X_j2.
    let r2 = rf * rpy_matrix(J2_RPY);
    let p2 = rf * Vector3::from(J2_XYZ) + pf;
    let (roll, pitch, yaw) = nalgebra::Rotation3::from_matrix_unchecked(r2).euler_angles();
    assert!((rpy_matrix([roll, pitch, yaw]) - r2).norm() < 1e-14, "rpy extraction");
    let urdf = format!(
        "<robot name=\"merged\">{BASE}<link name=\"l1\">{}</link>{L2}{L3}{J1}{}{J3}</robot>",
        inertial(mass, com.into(), [0.0; 3], &inertia),
        j2("l1", p2.into(), [roll, pitch, yaw]),
    );
    (urdf, mass, com, inertia)
}

#[test]
fn fixed_joint_lumping_equals_merging_by_hand() {
    let a = Model::from_urdf_str(&with_fixed_link()).unwrap();
    let (merged, mass, com, inertia) = merged_by_hand();
    let b = Model::from_urdf_str(&merged).unwrap();
    assert_eq!(a.joint_names(), ["j1", "j2", "j3"]);
    assert_eq!(b.joint_names(), a.joint_names());
    // The lumped body of j1 is the hand-merged one.
    let lumped = &a.joints()[0].inertia;
    assert!((lumped.mass - mass).abs() < 1e-14, "mass {} vs {mass}", lumped.mass);
    assert_close("lumped COM", lumped.com().as_slice(), com.as_slice(), 1e-14);
    assert_close("lumped inertia", lumped.inertia_about_com().as_slice(), inertia.as_slice(), 1e-13);
    assert_close("j2 placement", a.joints()[1].placement.rot.as_slice(), b.joints()[1].placement.rot.as_slice(), 1e-14);
    assert!((a.total_mass() - (3.0 + mass + 1.9)).abs() < 1e-13);

    let (mut da, mut db) = (Data::new(&a), Data::new(&b));
    let mut rng = rng(2024);
    let tool = a.frame_id("tool").unwrap();
    let l1 = a.frame_id("l1").unwrap();
    assert_eq!(a.frame(tool).joint, Some(0), "the tool frame rides on j1's body");
    assert!(b.frame_id("tool").is_err());
    for k in 0..20 {
        let (q, v, acc) = random_state(&a, &mut rng);
        let tag = format!("state {k}");
        let tau_a = dynamics::rnea(&a, &mut da, &q, &v, &acc).unwrap().clone();
        let tau_b = dynamics::rnea(&b, &mut db, &q, &v, &acc).unwrap().clone();
        assert_close(&format!("{tag}: rnea"), tau_a.as_slice(), tau_b.as_slice(), 1e-12);
        assert_close_matrix(&format!("{tag}: M"), dynamics::crba(&a, &mut da, &q).unwrap(), dynamics::crba(&b, &mut db, &q).unwrap(), 1e-12);
        assert_close_matrix(
            &format!("{tag}: C"),
            dynamics::coriolis_matrix(&a, &mut da, &q, &v).unwrap(),
            dynamics::coriolis_matrix(&b, &mut db, &q, &v).unwrap(),
            1e-12,
        );
        assert_close(
            &format!("{tag}: aba"),
            dynamics::aba(&a, &mut da, &q, &v, tau_a.as_slice()).unwrap().as_slice(),
            dynamics::aba(&b, &mut db, &q, &v, tau_b.as_slice()).unwrap().as_slice(),
            1e-10,
        );
        assert!(
            (dynamics::potential_energy(&a, &mut da, &q).unwrap() - dynamics::potential_energy(&b, &mut db, &q).unwrap()).abs() < 1e-12
        );
        for link in ["l1", "l2", "l3"] {
            let (fa, fb) = (a.frame_id(link).unwrap(), b.frame_id(link).unwrap());
            assert_close_matrix(
                &format!("{tag}: J of {link}"),
                dynamics::frame_jacobian(&a, &mut da, &q, fa, ReferenceFrame::LocalWorldAligned).unwrap(),
                dynamics::frame_jacobian(&b, &mut db, &q, fb, ReferenceFrame::LocalWorldAligned).unwrap(),
                1e-12,
            );
        }
        // The fixed link stays a frame: its placement is l1's composed with the fixed joint's origin.
        let x_l1 = pose(&a, &mut da, &q, l1);
        let x_tool = pose(&a, &mut da, &q, tool);
        let rf = rpy_matrix(FIXED_RPY);
        assert_close(&format!("{tag}: tool R"), x_tool.rot.as_slice(), (x_l1.rot * rf).as_slice(), 1e-14);
        let p = x_l1.rot * Vector3::from(FIXED_XYZ) + x_l1.trans;
        assert_close(&format!("{tag}: tool p"), x_tool.trans.as_slice(), p.as_slice(), 1e-14);
    }
}

/// `<inertial><origin rpy>` rotates the tensor: I_link = R I Rᵀ. A chain of three joints with non-parallel axes
/// sees the whole tensor of the last links.
#[test]
fn inertial_rpy_rotates_the_tensor() {
    let rpy = [0.4, -0.7, 1.2];
    let diagonal = Matrix3::from_diagonal(&Vector3::new(0.02, 0.05, 0.04));
    let r = rpy_matrix(rpy);
    let chain = |inertial_of_l2: String| {
        format!(
            "<robot name=\"rpy\"><link name=\"base\"/>\
             <link name=\"l1\"><inertial><origin xyz=\"0 0 0.1\"/><mass value=\"1\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial></link>\
             <link name=\"l2\">{inertial_of_l2}</link>\
             <link name=\"l3\"><inertial><origin xyz=\"0.05 0 0\" rpy=\"{}\"/><mass value=\"0.5\"/><inertia {}/></inertial></link>\
             <joint name=\"a\" type=\"revolute\"><parent link=\"base\"/><child link=\"l1\"/><axis xyz=\"0 0 1\"/><limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/></joint>\
             <joint name=\"b\" type=\"revolute\"><parent link=\"l1\"/><child link=\"l2\"/><origin xyz=\"0 0 0.2\"/><axis xyz=\"0 1 0\"/><limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/></joint>\
             <joint name=\"c\" type=\"continuous\"><parent link=\"l2\"/><child link=\"l3\"/><origin xyz=\"0.3 0 0\"/><axis xyz=\"1 0 0\"/></joint>\
             </robot>",
            triple(rpy),
            inertia_attrs(&diagonal),
        )
    };
    let rotated = Model::from_urdf_str(&chain(inertial(2.0, [0.1, 0.02, -0.03], rpy, &diagonal))).unwrap();
    let explicit = Model::from_urdf_str(&chain(inertial(2.0, [0.1, 0.02, -0.03], [0.0; 3], &(r * diagonal * r.transpose())))).unwrap();
    let ignored = Model::from_urdf_str(&chain(inertial(2.0, [0.1, 0.02, -0.03], [0.0; 3], &diagonal))).unwrap();
    // l3's inertial rpy rotates its tensor too: check it against l3's lumped-free body directly.
    let l3 = &rotated.joints()[2].inertia;
    assert_close("l3 inertia", l3.inertia_about_com().as_slice(), (r * diagonal * r.transpose()).as_slice(), 1e-15);
    let (mut d1, mut d2, mut d3) = (Data::new(&rotated), Data::new(&explicit), Data::new(&ignored));
    let mut rng = rng(77);
    let mut largest_difference: f64 = 0.0;
    for k in 0..20 {
        let q = random_q(&rotated, &mut rng);
        let m1 = dynamics::crba(&rotated, &mut d1, &q).unwrap().clone();
        let m2 = dynamics::crba(&explicit, &mut d2, &q).unwrap().clone();
        let m3 = dynamics::crba(&ignored, &mut d3, &q).unwrap().clone();
        assert_close_matrix(&format!("state {k}: M"), &m1, &m2, 1e-14);
        largest_difference = largest_difference.max(max_diff(m1.as_slice(), m3.as_slice()));
    }
    // The rotation matters: a parser that ignored the rpy would fail the comparison above.
    assert!(largest_difference > 1e-3, "rpy made no difference ({largest_difference:e})");
}

/// Observed and documented order: q follows a depth-first pre-order walk of the tree from the root link, visiting
/// a link's child joints in the order the file lists them (not by name, as Pinocchio does; the same as MuJoCo and
/// urdf-rs), fixed joints being transparent. The order of the `<link>` elements does not matter. Frames (one per
/// link) are listed in the same depth-first pre-order of links.
#[test]
fn q_order_is_depth_first_in_file_order() {
    // base ── zeta (revolute) ── z1 ── zeta_child (revolute) ── z2
    //    │                      └── fixed_hop (fixed) ── zf ── after_fixed (continuous) ── z3
    //    └── alpha (prismatic) ── a1 ── alpha_child (revolute) ── a2
    // The joints are listed in the file in the order: alpha_child, zeta, after_fixed, alpha, fixed_hop, zeta_child.
    let limit = r#"<limit lower="-1" upper="1" effort="1" velocity="1"/>"#;
    let joint = |name: &str, kind: &str, parent: &str, child: &str| {
        let limit = if kind == "revolute" || kind == "prismatic" { limit } else { "" };
        format!(r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/><origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>{limit}</joint>"#)
    };
    let links: String = ["a2", "z3", "zf", "base", "z1", "a1", "z2"]
        .iter()
        .map(|l| format!(r#"<link name="{l}"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>"#))
        .collect();
    let joints = [
        joint("alpha_child", "revolute", "a1", "a2"),
        joint("zeta", "revolute", "base", "z1"),
        joint("after_fixed", "continuous", "zf", "z3"),
        joint("alpha", "prismatic", "base", "a1"),
        joint("fixed_hop", "fixed", "z1", "zf"),
        joint("zeta_child", "revolute", "z1", "z2"),
    ]
    .concat();
    let model = Model::from_urdf_str(&format!("<robot name=\"order\">{links}{joints}</robot>")).unwrap();
    // base's child joints in file order: zeta, alpha. z1's: fixed_hop (→ after_fixed), zeta_child.
    assert_eq!(model.joint_names(), ["zeta", "after_fixed", "zeta_child", "alpha", "alpha_child"]);
    let parents: Vec<Option<usize>> = model.joints().iter().map(|j| j.parent).collect();
    assert_eq!(parents, [None, Some(0), Some(0), None, Some(3)]);
    let frames: Vec<&str> = model.frames().iter().map(|f| f.name.as_str()).collect();
    assert_eq!(frames, ["base", "z1", "zf", "z3", "z2", "a1", "a2"]);
    assert_eq!(model.frame(model.frame_id("zf").unwrap()).joint, Some(0));
    assert!(!model.joints()[3].continuous && model.joints()[1].continuous);
}
