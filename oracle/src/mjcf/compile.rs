//! From the element tree to a [`Model`]: compiler settings, options, assets,
//! the body tree (frames flattened, defaults applied, inertia from geoms),
//! actuators, equalities and contact excludes.

use super::attrs::{self, Angles, boolean, fixed, integer, keyword, prefix, scalar, signed, unit};
use super::defaults::{Defaults, View};
use super::geom_inertia::{self, Part};
use super::schema;
use super::tree::Element;
use crate::compile_common::{self as common, FRICTION, SOLIMP, SOLREF};
use crate::error::{OracleError, Result};
use crate::model::*;
use nalgebra::{Matrix3, SymmetricEigen, UnitQuaternion, Vector3};
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

/// A rigid transform (position, orientation).
#[derive(Clone, Copy, Debug)]
struct Pose {
    pos: Vector3<f64>,
    quat: UnitQuaternion<f64>,
}

impl Pose {
    const IDENTITY: Pose = Pose {
        pos: Vector3::new(0.0, 0.0, 0.0),
        quat: UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(1.0, 0.0, 0.0, 0.0)),
    };

    /// `self ∘ other`: `other` expressed in `self`'s frame, mapped to the parent.
    fn then(&self, other: &Pose) -> Pose {
        Pose {
            pos: self.pos + self.quat * other.pos,
            quat: self.quat * other.quat,
        }
    }
}

#[derive(Clone, Copy, PartialEq)]
enum FromGeom {
    Never,
    Always,
    Auto,
}

struct Settings {
    angles: Angles,
    from_geom: FromGeom,
    autolimits: bool,
    /// Geom groups that contribute to body inertia.
    inertia_groups: [i64; 2],
}

/// Where an element sits once frames are flattened.
struct Placed<'e> {
    el: &'e Element,
    pose: Pose,
    class: usize,
}

struct Builder<'a> {
    defaults: &'a Defaults,
    s: Settings,
    m: Model,
    mesh_ids: HashMap<String, usize>,
}

/// Compiles the expanded element tree of `source` into a model.
pub(crate) fn compile(root: &Element, source: Arc<PathBuf>) -> Result<Model> {
    if let Some((k, _)) = root.attrs.iter().find(|(k, _)| k != "model") {
        return Err(root.error(format!("unknown attribute '{k}'")));
    }
    let section = |tag: &'static str| root.children.iter().filter(move |c| c.tag == tag);
    for c in &root.children {
        match c.tag.as_str() {
            "compiler" | "option" | "default" | "asset" | "worldbody" | "actuator" | "equality"
            | "contact" | "size" | "statistic" | "visual" | "custom" | "keyframe" | "sensor" => {}
            "tendon" | "deformable" | "extension" => {
                if !c.children.is_empty() {
                    return Err(c.error("not supported by the oracle (it changes the dynamics)"));
                }
            }
            other => return Err(c.error(format!("unknown element <{other}> in <mujoco>"))),
        }
    }
    let s = settings(section("compiler"))?;
    let defaults_els: Vec<&Element> = section("default").collect();
    let defaults = Defaults::parse(&defaults_els)?;
    let worldbodies: Vec<&Element> = section("worldbody").collect();
    let world_loc = worldbodies
        .first()
        .map(|w| w.loc.clone())
        .unwrap_or_else(|| Location {
            file: source.clone(),
            line: 1,
        });
    let mut b = Builder {
        defaults: &defaults,
        s,
        m: common::new_model(source, world_loc),
        mesh_ids: HashMap::new(),
    };
    for el in section("option") {
        b.option(el)?;
    }
    for el in section("asset") {
        b.assets(el)?;
    }
    b.world(&worldbodies)?;
    for el in section("actuator") {
        b.actuators(el)?;
    }
    for el in section("equality") {
        b.equalities(el)?;
    }
    for el in section("contact") {
        b.contacts(el)?;
    }
    common::finish(b.m)
}

fn settings<'e>(compilers: impl Iterator<Item = &'e Element>) -> Result<Settings> {
    let mut s = Settings {
        angles: Angles {
            degree: true,
            eulerseq: *b"xyz",
        },
        from_geom: FromGeom::Auto,
        autolimits: true,
        inertia_groups: [0, 5],
    };
    for el in compilers {
        for (k, v) in &el.attrs {
            if schema::allows("compiler", k) == Some(false) {
                return Err(el.error(format!("unknown attribute '{k}'")));
            }
            match k.as_str() {
                "angle" => s.angles.degree = keyword(el, k, v, &["degree", "radian"])? == "degree",
                "eulerseq" => {
                    let b = v.trim().as_bytes();
                    if b.len() != 3 || !b.iter().all(|c| b"xyzXYZ".contains(c)) {
                        return Err(el.error(format!(
                            "attribute 'eulerseq': '{v}' is not 3 characters of xyzXYZ"
                        )));
                    }
                    s.angles.eulerseq = [b[0], b[1], b[2]];
                }
                "inertiafromgeom" => {
                    s.from_geom = match keyword(el, k, v, &["false", "true", "auto"])? {
                        "false" => FromGeom::Never,
                        "true" => FromGeom::Always,
                        _ => FromGeom::Auto,
                    }
                }
                "autolimits" => s.autolimits = boolean(el, k, v)?,
                "coordinate" if keyword(el, k, v, &["local", "global"])? == "global" => {
                    return Err(el.error("coordinate=\"global\" is not supported"));
                }
                "boundmass" | "boundinertia" if scalar(el, k, v)? != 0.0 => {
                    return Err(el.error(format!("attribute '{k}' is not supported")));
                }
                "settotalmass" if scalar(el, k, v)? > 0.0 => {
                    return Err(el.error("attribute 'settotalmass' is not supported"));
                }
                "balanceinertia" | "fusestatic" if boolean(el, k, v)? => {
                    return Err(el.error(format!("{k}=\"true\" is not supported")));
                }
                "inertiagrouprange" => {
                    let r = fixed::<2>(el, k, v)?;
                    if r.iter().any(|x| x.fract() != 0.0) || r[0] > r[1] {
                        return Err(el.error(format!(
                            "attribute 'inertiagrouprange': '{v}' is not two ordered integers"
                        )));
                    }
                    s.inertia_groups = [r[0] as i64, r[1] as i64];
                }
                // Paths and mesh processing options: accepted, meshes are not loaded.
                _ => {}
            }
        }
    }
    Ok(s)
}

impl Builder<'_> {
    fn option(&mut self, el: &Element) -> Result<()> {
        for (k, v) in &el.attrs {
            if schema::allows("option", k) == Some(false) {
                return Err(el.error(format!("unknown attribute '{k}'")));
            }
            match k.as_str() {
                "timestep" => {
                    let t = scalar(el, k, v)?;
                    if t <= 0.0 {
                        return Err(el.error("attribute 'timestep' must be positive"));
                    }
                    self.m.opt.timestep = t;
                }
                "gravity" => self.m.opt.gravity = Vector3::from(fixed::<3>(el, k, v)?),
                "density" | "viscosity" if scalar(el, k, v)? != 0.0 => {
                    return Err(
                        el.error(format!("attribute '{k}': fluid forces are not supported"))
                    );
                }
                "wind" if fixed::<3>(el, k, v)? != [0.0; 3] => {
                    return Err(el.error("attribute 'wind': fluid forces are not supported"));
                }
                _ => {}
            }
        }
        for f in &el.children {
            if f.tag != "flag" {
                return Err(f.error(format!("unknown element <{}> in <option>", f.tag)));
            }
            for (k, v) in &f.attrs {
                if !schema::FLAGS.contains(&k.as_str()) {
                    return Err(f.error(format!("unknown flag '{k}'")));
                }
                let on = keyword(f, k, v, &["enable", "disable"])? == "enable";
                match k.as_str() {
                    "gravity" => self.m.opt.gravity_enabled = on,
                    "spring" => self.m.opt.spring_enabled = on,
                    "damper" => self.m.opt.damper_enabled = on,
                    "passive" => {
                        self.m.opt.spring_enabled = on;
                        self.m.opt.damper_enabled = on;
                    }
                    _ => {}
                }
            }
        }
        Ok(())
    }

    fn assets(&mut self, el: &Element) -> Result<()> {
        for a in &el.children {
            match a.tag.as_str() {
                "mesh" => {
                    let v = View::new(a, self.defaults, 0)?;
                    let file = v.get("file").map(str::to_string);
                    let name = match (v.get("name"), &file) {
                        (Some(n), _) => n.to_string(),
                        (None, Some(f)) => std::path::Path::new(f)
                            .file_stem()
                            .map(|s| s.to_string_lossy().into_owned())
                            .unwrap_or_default(),
                        (None, None) => return Err(a.error("a mesh needs a 'name' or a 'file'")),
                    };
                    let scale = match v.get("scale") {
                        Some(t) => fixed::<3>(a, "scale", t)?,
                        None => [1.0; 3],
                    };
                    if self
                        .mesh_ids
                        .insert(name.clone(), self.m.meshes.len())
                        .is_some()
                    {
                        return Err(a.error(format!("mesh '{name}' defined twice")));
                    }
                    self.m.meshes.push(Mesh { name, file, scale });
                }
                "texture" | "material" | "skin" => {}
                "hfield" => return Err(a.error("height fields are not supported")),
                other => return Err(a.error(format!("unknown element <{other}> in <asset>"))),
            }
        }
        Ok(())
    }

    /// The contents of the `<worldbody>`s (the world body itself exists already).
    fn world(&mut self, worldbodies: &[&Element]) -> Result<()> {
        let mut items = Vec::new();
        for w in worldbodies {
            if let Some((k, _)) = w.attrs.first() {
                return Err(w.error(format!("unknown attribute '{k}'")));
            }
            self.collect(w, Pose::IDENTITY, 0, &mut items)?;
        }
        self.contents(0, &items)
    }

    /// Lists the elements of a body, flattening `<frame>`s into poses and classes.
    fn collect<'e>(
        &self,
        el: &'e Element,
        pose: Pose,
        class: usize,
        out: &mut Vec<Placed<'e>>,
    ) -> Result<()> {
        for c in &el.children {
            match c.tag.as_str() {
                "frame" => {
                    View::new(c, self.defaults, class)?;
                    let inner = self.defaults.select(c, "childclass", class)?;
                    let p = pose.then(&self.local_pose(c, |k| c.own(k))?);
                    self.collect(c, p, inner, out)?;
                }
                "inertial" | "joint" | "freejoint" | "geom" | "site" | "body" => {
                    out.push(Placed { el: c, pose, class })
                }
                "camera" | "light" => {}
                "composite" | "flexcomp" | "plugin" | "attach" | "replicate" => {
                    return Err(c.error("not supported by the oracle"));
                }
                other => {
                    return Err(c.error(format!("unknown element <{other}> in <{}>", el.tag)));
                }
            }
        }
        Ok(())
    }

    fn local_pose<'v>(&self, el: &Element, get: impl Fn(&str) -> Option<&'v str>) -> Result<Pose> {
        let pos = match get("pos") {
            Some(t) => Vector3::from(fixed::<3>(el, "pos", t)?),
            None => Vector3::zeros(),
        };
        let quat = attrs::orientation(el, &get, &self.s.angles)?.unwrap_or_default();
        Ok(Pose { pos, quat })
    }

    fn body(&mut self, p: &Placed, parent: usize) -> Result<()> {
        let el = p.el;
        let v = View::new(el, self.defaults, p.class)?;
        let inner = self.defaults.select(el, "childclass", p.class)?;
        let pose = p.pose.then(&self.local_pose(el, |k| el.own(k))?);
        let mocap = match el.own("mocap") {
            Some(t) => boolean(el, "mocap", t)?,
            None => false,
        };
        if let Some(t) = v.get("gravcomp")
            && scalar(el, "gravcomp", t)? != 0.0
        {
            return Err(el.error("attribute 'gravcomp' is not supported"));
        }
        if mocap && parent != 0 {
            return Err(el.error("a mocap body must be a child of the world"));
        }
        let id = common::add_body(
            &mut self.m,
            el.own("name").map(str::to_string),
            parent,
            pose.pos,
            pose.quat,
            el.loc.clone(),
        );
        self.m.bodies[id].mocap = mocap;
        let mut items = Vec::new();
        self.collect(el, Pose::IDENTITY, inner, &mut items)?;
        self.contents(id, &items)
    }

    /// Joints, inertia, geoms and sites of body `id`, then its child bodies.
    fn contents(&mut self, id: usize, items: &[Placed]) -> Result<()> {
        let mut inertial = None;
        let mut parts = Vec::new();
        for it in items {
            match it.el.tag.as_str() {
                "joint" | "freejoint" => {
                    if id == 0 {
                        return Err(it.el.error("the world body cannot have joints"));
                    }
                    self.joint(it, id)?;
                }
                "inertial" => {
                    if id == 0 {
                        return Err(it.el.error("the world body cannot have an <inertial>"));
                    }
                    if inertial.is_some() {
                        return Err(it.el.error("a body can have only one <inertial>"));
                    }
                    inertial = Some(self.inertial(it)?);
                }
                "geom" => {
                    if let Some(part) = self.geom(it, id)? {
                        parts.push(part);
                    }
                }
                "site" => self.site(it, id)?,
                _ => {}
            }
        }
        if id != 0 {
            let from_geom = match self.s.from_geom {
                FromGeom::Always => true,
                FromGeom::Auto => inertial.is_none(),
                FromGeom::Never => false,
            };
            let (mass, ipos, inertia) = if from_geom {
                if let Some(g) = self.m.geoms.iter().find(|g| {
                    g.body == id && matches!(g.shape, GeomShape::Mesh(_) | GeomShape::Plane)
                }) {
                    return Err(OracleError::Element {
                        loc: g.loc.clone(),
                        element: "geom".into(),
                        message: "cannot derive body inertia from a mesh or plane geom \
                                  (meshes are not loaded): give the body an <inertial>"
                            .into(),
                    });
                }
                geom_inertia::combine(&parts)
            } else {
                inertial.unwrap_or((0.0, Vector3::zeros(), Matrix3::zeros()))
            };
            let b = &mut self.m.bodies[id];
            b.mass = mass;
            b.ipos = ipos;
            b.inertia = inertia;
        }
        for it in items.iter().filter(|it| it.el.tag == "body") {
            self.body(it, id)?;
        }
        Ok(())
    }

    fn joint(&mut self, p: &Placed, body: usize) -> Result<()> {
        let el = p.el;
        let (v, kind) = if el.tag == "freejoint" {
            (
                View::with_tag(el, self.defaults, p.class, "freejoint")?,
                JointKind::Free,
            )
        } else {
            let v = View::new(el, self.defaults, p.class)?;
            let kind = match v
                .get("type")
                .map(|t| keyword(el, "type", t, &["free", "ball", "slide", "hinge"]))
                .transpose()?
            {
                Some("free") => JointKind::Free,
                Some("ball") => JointKind::Ball,
                Some("slide") => JointKind::Slide,
                _ => JointKind::Hinge,
            };
            (v, kind)
        };
        let num = |name: &str, default: f64| -> Result<f64> {
            v.get(name).map_or(Ok(default), |t| scalar(el, name, t))
        };
        let angular = matches!(kind, JointKind::Hinge | JointKind::Ball);
        let to_si = |x: f64| if angular { self.s.angles.to_rad(x) } else { x };
        let pos = match v.get("pos") {
            Some(t) => Vector3::from(fixed::<3>(el, "pos", t)?),
            None => Vector3::zeros(),
        };
        let axis = match v.get("axis") {
            Some(t) => unit(el, "axis", Vector3::from(fixed::<3>(el, "axis", t)?))?,
            None => Vector3::z(),
        };
        let range = match v.get("range") {
            Some(t) => {
                let r = fixed::<2>(el, "range", t)?;
                Some([to_si(r[0]), to_si(r[1])])
            }
            None => None,
        };
        let limited = match v.get("limited") {
            Some(t) => match keyword(el, "limited", t, &["true", "false", "auto"])? {
                "true" => true,
                "false" => false,
                _ => self.s.autolimits && range.is_some(),
            },
            None => self.s.autolimits && range.is_some(),
        };
        let range = range.unwrap_or([0.0, 0.0]);
        if limited && range[0] >= range[1] && kind != JointKind::Ball {
            return Err(el.error(format!(
                "attribute 'range': lower limit {} is not below upper limit {}",
                range[0], range[1]
            )));
        }
        if v.get("springdamper")
            .is_some_and(|t| t.split_whitespace().any(|x| x != "0"))
        {
            return Err(el.error("attribute 'springdamper' is not supported"));
        }
        if v.get("actuatorgravcomp") == Some("true") {
            return Err(el.error("attribute 'actuatorgravcomp' is not supported"));
        }
        for k in ["stiffness", "damping", "armature", "frictionloss"] {
            if num(k, 0.0)? < 0.0 {
                return Err(el.error(format!("attribute '{k}' must be non-negative")));
            }
        }
        let b = &self.m.bodies[body];
        if kind == JointKind::Free {
            if b.parent != 0 {
                return Err(el.error("a free joint can only be used in a child of the world"));
            }
            if b.joint_count > 0 {
                return Err(el.error("a free joint must be the only joint of its body"));
            }
        } else if let Some(prev) =
            (b.joint_count > 0).then(|| &self.m.joints[self.m.joints.len() - 1])
        {
            if prev.kind == JointKind::Free {
                return Err(el.error("a free joint must be the only joint of its body"));
            }
            // MuJoCo's ball axes are the body's final axes: no rotation may follow.
            if prev.kind == JointKind::Ball && kind != JointKind::Slide {
                return Err(el.error(
                    "a ball joint cannot be followed by a rotational joint in the same body",
                ));
            }
            if b.dof_count + kind.nv() > 6 {
                return Err(el.error("a body can have at most 6 dofs"));
            }
        }
        let (q0, qs): (Vec<f64>, Vec<f64>) = match kind {
            JointKind::Free => {
                let (p, q) = (b.pos, b.quat);
                let v = vec![p.x, p.y, p.z, q.w, q.i, q.j, q.k];
                (v.clone(), v)
            }
            JointKind::Ball => (vec![1.0, 0.0, 0.0, 0.0], vec![1.0, 0.0, 0.0, 0.0]),
            _ => (
                vec![to_si(num("ref", 0.0)?)],
                vec![to_si(num("springref", 0.0)?)],
            ),
        };
        let solref_limit = match v.get("solreflimit") {
            Some(t) => prefix::<2>(el, "solreflimit", t, SOLREF)?,
            None => SOLREF,
        };
        let solimp_limit = match v.get("solimplimit") {
            Some(t) => prefix::<5>(el, "solimplimit", t, SOLIMP)?,
            None => SOLIMP,
        };
        let joint = Joint {
            name: v.get("name").map(str::to_string),
            kind,
            body,
            pos: if kind == JointKind::Free {
                Vector3::zeros()
            } else {
                p.pose.pos + p.pose.quat * pos
            },
            axis: if kind == JointKind::Free {
                Vector3::z()
            } else {
                p.pose.quat * axis
            },
            limited,
            range,
            stiffness: num("stiffness", 0.0)?,
            damping: num("damping", 0.0)?,
            armature: num("armature", 0.0)?,
            frictionloss: num("frictionloss", 0.0)?,
            solref_limit,
            solimp_limit,
            qpos_adr: 0,
            dof_adr: 0,
            loc: el.loc.clone(),
        };
        common::add_joint(&mut self.m, joint, &q0, &qs);
        Ok(())
    }

    /// `(mass, centre of mass, inertia about it)` in body coordinates.
    fn inertial(&self, p: &Placed) -> Result<(f64, Vector3<f64>, Matrix3<f64>)> {
        let el = p.el;
        View::new(el, self.defaults, p.class)?;
        let local = self.local_pose(el, |k| el.own(k))?;
        let mass = scalar(
            el,
            "mass",
            el.own("mass")
                .ok_or_else(|| el.error("missing attribute 'mass'"))?,
        )?;
        if mass < 0.0 {
            return Err(el.error("attribute 'mass' must be non-negative"));
        }
        let inertia = match (el.own("diaginertia"), el.own("fullinertia")) {
            (Some(t), None) => {
                let d = Vector3::from(fixed::<3>(el, "diaginertia", t)?);
                check_principal(el, &d)?;
                let r = local.quat.to_rotation_matrix().into_inner();
                r * Matrix3::from_diagonal(&d) * r.transpose()
            }
            (None, Some(t)) => {
                if attrs::ORIENTATION.iter().any(|k| el.own(k).is_some()) {
                    return Err(el.error("'fullinertia' cannot be combined with an orientation"));
                }
                let f = fixed::<6>(el, "fullinertia", t)?;
                let m = Matrix3::new(f[0], f[3], f[4], f[3], f[1], f[5], f[4], f[5], f[2]);
                let eig = SymmetricEigen::new(m).eigenvalues;
                check_principal(el, &eig)?;
                m
            }
            (Some(_), Some(_)) => {
                return Err(el.error("give 'diaginertia' or 'fullinertia', not both"));
            }
            (None, None) => {
                return Err(el.error("missing attribute 'diaginertia' or 'fullinertia'"));
            }
        };
        let r = p.pose.quat.to_rotation_matrix().into_inner();
        Ok((
            mass,
            p.pose.pos + p.pose.quat * local.pos,
            r * inertia * r.transpose(),
        ))
    }

    /// Adds a geom; returns its inertia contribution (None for planes and meshes).
    fn geom(&mut self, p: &Placed, body: usize) -> Result<Option<Part>> {
        let el = p.el;
        let v = View::new(el, self.defaults, p.class)?;
        let ty = v.get("type").unwrap_or("sphere");
        let shape = match keyword(
            el,
            "type",
            ty,
            &[
                "plane",
                "hfield",
                "sphere",
                "capsule",
                "ellipsoid",
                "cylinder",
                "box",
                "mesh",
                "sdf",
            ],
        )? {
            "plane" => GeomShape::Plane,
            "sphere" => GeomShape::Sphere,
            "capsule" => GeomShape::Capsule,
            "ellipsoid" => GeomShape::Ellipsoid,
            "cylinder" => GeomShape::Cylinder,
            "box" => GeomShape::Box,
            "mesh" => {
                let name = v
                    .get("mesh")
                    .ok_or_else(|| el.error("a mesh geom needs a 'mesh'"))?;
                GeomShape::Mesh(
                    *self
                        .mesh_ids
                        .get(name)
                        .ok_or_else(|| el.error(format!("unknown mesh '{name}'")))?,
                )
            }
            other => return Err(el.error(format!("geom type '{other}' is not supported"))),
        };
        let mut size = match v.get("size") {
            Some(t) => prefix::<3>(el, "size", t, [0.0; 3])?,
            None => [0.0; 3],
        };
        let mut local = self.local_pose(el, |k| v.get(k))?;
        if let Some(t) = v.get("fromto") {
            let half;
            (local, half) = fromto(el, t)?;
            match shape {
                GeomShape::Capsule | GeomShape::Cylinder => size[1] = half,
                GeomShape::Box | GeomShape::Ellipsoid => size = [size[0], size[0], half],
                _ => return Err(el.error(format!("'fromto' is not valid for type '{ty}'"))),
            }
        }
        let needed = match shape {
            GeomShape::Sphere => 1,
            GeomShape::Capsule | GeomShape::Cylinder => 2,
            GeomShape::Box | GeomShape::Ellipsoid => 3,
            _ => 0,
        };
        if size[..needed].iter().any(|&x| x <= 0.0) {
            return Err(el.error(format!(
                "attribute 'size': type '{ty}' needs {needed} positive sizes"
            )));
        }
        let pose = p.pose.then(&local);
        let density = v
            .get("density")
            .map_or(Ok(1000.0), |t| scalar(el, "density", t))?;
        let mass = match v.get("mass") {
            Some(t) => scalar(el, "mass", t)?,
            None => geom_inertia::volume(&shape, &size).map_or(0.0, |vol| density * vol),
        };
        if mass < 0.0 {
            return Err(el.error("a geom's mass must be non-negative"));
        }
        if v.get("shellinertia") == Some("true") {
            return Err(el.error("attribute 'shellinertia' is not supported"));
        }
        if v.get("fluidshape").is_some_and(|t| t != "none") {
            return Err(el.error("fluid forces are not supported"));
        }
        let condim = v
            .get("condim")
            .map_or(Ok(3), |t| integer(el, "condim", t))?;
        if ![1, 3, 4, 6].contains(&condim) {
            return Err(el.error(format!("attribute 'condim': {condim} is not 1, 3, 4 or 6")));
        }
        let get3 = |k: &str, d: [f64; 3]| v.get(k).map_or(Ok(d), |t| prefix::<3>(el, k, t, d));
        let geom = Geom {
            name: v.get("name").map(str::to_string),
            body,
            shape: shape.clone(),
            size,
            pos: pose.pos,
            quat: pose.quat,
            mass,
            friction: get3("friction", FRICTION)?,
            condim,
            contype: v
                .get("contype")
                .map_or(Ok(1), |t| integer(el, "contype", t))?,
            conaffinity: v
                .get("conaffinity")
                .map_or(Ok(1), |t| integer(el, "conaffinity", t))?,
            solref: v
                .get("solref")
                .map_or(Ok(SOLREF), |t| prefix::<2>(el, "solref", t, SOLREF))?,
            solimp: v
                .get("solimp")
                .map_or(Ok(SOLIMP), |t| prefix::<5>(el, "solimp", t, SOLIMP))?,
            margin: v
                .get("margin")
                .map_or(Ok(0.0), |t| scalar(el, "margin", t))?,
            gap: v.get("gap").map_or(Ok(0.0), |t| scalar(el, "gap", t))?,
            priority: v
                .get("priority")
                .map_or(Ok(0), |t| signed(el, "priority", t))?,
            solmix: v
                .get("solmix")
                .map_or(Ok(1.0), |t| scalar(el, "solmix", t))?,
            loc: el.loc.clone(),
        };
        self.m.geoms.push(geom);
        let group = v.get("group").map_or(Ok(0), |t| integer(el, "group", t))? as i64;
        let [lo, hi] = self.s.inertia_groups;
        if group < lo || group > hi || mass < 1e-15 {
            return Ok(None);
        }
        Ok(
            geom_inertia::principal_inertia(&shape, &size, mass).map(|principal| Part {
                mass,
                pos: pose.pos,
                quat: pose.quat,
                principal,
            }),
        )
    }

    fn site(&mut self, p: &Placed, body: usize) -> Result<()> {
        let el = p.el;
        let v = View::new(el, self.defaults, p.class)?;
        let mut local = self.local_pose(el, |k| v.get(k))?;
        if let Some(t) = v.get("fromto") {
            local = fromto(el, t)?.0;
        }
        let pose = p.pose.then(&local);
        self.m.sites.push(Site {
            name: v.get("name").map(str::to_string),
            body,
            pos: pose.pos,
            quat: pose.quat,
        });
        Ok(())
    }

    fn actuators(&mut self, sec: &Element) -> Result<()> {
        for el in &sec.children {
            let kind = el.tag.as_str();
            if !["motor", "position", "velocity", "general"].contains(&kind) {
                return Err(el.error(format!("actuator <{kind}> is not supported")));
            }
            let v = View::new(el, self.defaults, 0)?;
            for t in [
                "tendon",
                "site",
                "body",
                "jointinparent",
                "slidersite",
                "cranksite",
            ] {
                if v.get(t).is_some() {
                    return Err(
                        el.error(format!("transmission '{t}' is not supported (use 'joint')"))
                    );
                }
            }
            let jname = v
                .get("joint")
                .ok_or_else(|| el.error("missing attribute 'joint'"))?;
            let joint = self
                .m
                .joint(jname)
                .ok_or_else(|| el.error(format!("unknown joint '{jname}'")))?;
            let num = |k: &str, d: f64| v.get(k).map_or(Ok(d), |t| scalar(el, k, t));
            let gear = v
                .get("gear")
                .map_or(Ok([1.0, 0.0, 0.0, 0.0, 0.0, 0.0]), |t| {
                    prefix::<6>(el, "gear", t, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
                })?[0];
            let range = |lim: &str, rng: &str| -> Result<Option<[f64; 2]>> {
                let r = v.get(rng).map(|t| fixed::<2>(el, rng, t)).transpose()?;
                let on = match v.get(lim) {
                    Some(t) => match keyword(el, lim, t, &["true", "false", "auto"])? {
                        "true" => true,
                        "false" => false,
                        _ => self.s.autolimits && r.is_some(),
                    },
                    None => self.s.autolimits && r.is_some(),
                };
                if on && r.is_none_or(|r| r[0] >= r[1]) {
                    return Err(el.error(format!("'{lim}' needs a valid '{rng}'")));
                }
                Ok(if on { r } else { None })
            };
            let (gain, bias) = match kind {
                "motor" => (1.0, [0.0; 3]),
                "position" => {
                    for k in ["dampratio", "timeconst"] {
                        if num(k, 0.0)? != 0.0 {
                            return Err(el.error(format!("attribute '{k}' is not supported")));
                        }
                    }
                    let (kp, kv) = (num("kp", 1.0)?, num("kv", 0.0)?);
                    (kp, [0.0, -kp, -kv])
                }
                "velocity" => {
                    let kv = num("kv", 1.0)?;
                    (kv, [0.0, 0.0, -kv])
                }
                _ => {
                    if v.get("dyntype").is_some_and(|t| t != "none") {
                        return Err(el.error("only dyntype=\"none\" is supported"));
                    }
                    if v.get("gaintype").is_some_and(|t| t != "fixed") {
                        return Err(el.error("only gaintype=\"fixed\" is supported"));
                    }
                    let biastype = keyword(
                        el,
                        "biastype",
                        v.get("biastype").unwrap_or("none"),
                        &["none", "affine"],
                    )?;
                    let g = v.get("gainprm").map_or(Ok([1.0, 0.0, 0.0]), |t| {
                        prefix::<3>(el, "gainprm", &first_n(t, 3), [1.0, 0.0, 0.0])
                    })?;
                    let b = v.get("biasprm").map_or(Ok([0.0; 3]), |t| {
                        prefix::<3>(el, "biasprm", &first_n(t, 3), [0.0; 3])
                    })?;
                    (g[0], if biastype == "affine" { b } else { [0.0; 3] })
                }
            };
            self.m.actuators.push(Actuator {
                name: v.get("name").map(str::to_string),
                kind: kind.to_string(),
                joint,
                gear,
                gain,
                bias,
                ctrlrange: range("ctrllimited", "ctrlrange")?,
                forcerange: range("forcelimited", "forcerange")?,
            });
        }
        Ok(())
    }

    fn equalities(&mut self, sec: &Element) -> Result<()> {
        for el in &sec.children {
            let v = View::with_tag(el, self.defaults, 0, "equality")?;
            let body = |k: &str| -> Result<Option<usize>> {
                v.get(k)
                    .map(|n| {
                        self.m
                            .body(n)
                            .ok_or_else(|| el.error(format!("unknown body '{n}'")))
                    })
                    .transpose()
            };
            let active = v
                .get("active")
                .map_or(Ok(true), |t| boolean(el, "active", t))?;
            let solref = v
                .get("solref")
                .map_or(Ok(SOLREF), |t| prefix::<2>(el, "solref", t, SOLREF))?;
            let solimp = v
                .get("solimp")
                .map_or(Ok(SOLIMP), |t| prefix::<5>(el, "solimp", t, SOLIMP))?;
            if v.get("site1").is_some() || v.get("site2").is_some() {
                return Err(el.error("site-based equality constraints are not supported"));
            }
            let eq = match el.tag.as_str() {
                "weld" => {
                    let body1 =
                        body("body1")?.ok_or_else(|| el.error("missing attribute 'body1'"))?;
                    let body2 = body("body2")?.unwrap_or(0);
                    let (relpos, relquat) = match v.get("relpose") {
                        Some(t) => {
                            let r = fixed::<7>(el, "relpose", t)?;
                            let q = nalgebra::Quaternion::new(r[3], r[4], r[5], r[6]);
                            if q.norm() < 1e-14 {
                                (None, None)
                            } else {
                                (
                                    Some(Vector3::new(r[0], r[1], r[2])),
                                    Some(UnitQuaternion::from_quaternion(q)),
                                )
                            }
                        }
                        None => (None, None),
                    };
                    Equality::Weld {
                        body1,
                        body2,
                        solref,
                        solimp,
                        relpos,
                        relquat,
                        torquescale: v
                            .get("torquescale")
                            .map_or(Ok(1.0), |t| scalar(el, "torquescale", t))?,
                        active,
                    }
                }
                "connect" => Equality::Connect {
                    body1: body("body1")?.ok_or_else(|| el.error("missing attribute 'body1'"))?,
                    body2: body("body2")?.unwrap_or(0),
                    anchor: Vector3::from(fixed::<3>(
                        el,
                        "anchor",
                        v.get("anchor")
                            .ok_or_else(|| el.error("missing attribute 'anchor'"))?,
                    )?),
                    active,
                },
                "joint" => {
                    let joint = |k: &str| -> Result<Option<usize>> {
                        v.get(k)
                            .map(|n| {
                                self.m
                                    .joint(n)
                                    .ok_or_else(|| el.error(format!("unknown joint '{n}'")))
                            })
                            .transpose()
                    };
                    Equality::Joint {
                        joint1: joint("joint1")?
                            .ok_or_else(|| el.error("missing attribute 'joint1'"))?,
                        joint2: joint("joint2")?,
                        polycoef: v
                            .get("polycoef")
                            .map_or(Ok([0.0, 1.0, 0.0, 0.0, 0.0]), |t| {
                                prefix::<5>(el, "polycoef", t, [0.0, 1.0, 0.0, 0.0, 0.0])
                            })?,
                        active,
                    }
                }
                other => return Err(el.error(format!("equality <{other}> is not supported"))),
            };
            self.m.equalities.push(eq);
        }
        Ok(())
    }

    fn contacts(&mut self, sec: &Element) -> Result<()> {
        for el in &sec.children {
            match el.tag.as_str() {
                "exclude" => {
                    View::new(el, self.defaults, 0)?;
                    let body = |k: &str| -> Result<usize> {
                        let n = el
                            .own(k)
                            .ok_or_else(|| el.error(format!("missing attribute '{k}'")))?;
                        self.m
                            .body(n)
                            .ok_or_else(|| el.error(format!("unknown body '{n}'")))
                    };
                    let pair = (body("body1")?, body("body2")?);
                    self.m.excludes.push(pair);
                }
                "pair" => return Err(el.error("explicit contact pairs are not supported")),
                other => return Err(el.error(format!("unknown element <{other}> in <contact>"))),
            }
        }
        Ok(())
    }
}

/// The frame of a `fromto` segment (centre, +z along from − to as MuJoCo
/// does) and its half-length.
fn fromto(el: &Element, text: &str) -> Result<(Pose, f64)> {
    let f = fixed::<6>(el, "fromto", text)?;
    let (a, b) = (
        Vector3::new(f[0], f[1], f[2]),
        Vector3::new(f[3], f[4], f[5]),
    );
    let half = (a - b).norm() / 2.0;
    if half < 1e-14 {
        return Err(el.error("attribute 'fromto': the two points coincide"));
    }
    let pose = Pose {
        pos: (a + b) / 2.0,
        quat: attrs::z_to_quat((a - b) / (2.0 * half)),
    };
    Ok((pose, half))
}

fn check_principal(el: &Element, d: &Vector3<f64>) -> Result<()> {
    common::principal_problem(d).map_or(Ok(()), |msg| Err(el.error(msg)))
}

fn first_n(text: &str, n: usize) -> String {
    text.split_whitespace()
        .take(n)
        .collect::<Vec<_>>()
        .join(" ")
}
