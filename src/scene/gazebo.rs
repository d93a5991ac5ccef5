//! Gazebo worlds in: the static box and cylinder collision geometry of an SDF `.world` file
//! as a scene ([`SceneFile`]).
//!
//! What is read: every `<model>` of the `<world>` (nested models too) that is `<static>`,
//! its `<link>`s and their `<collision>`s whose `<geometry>` is a `<box>` or a `<cylinder>`.
//! Poses are composed model → link → collision in the plane: x, y and yaw compose as 2-D
//! rigid motions, z adds up. A non-zero roll or pitch is ignored with a warning naming its
//! line (a scene's solids are upright prisms). A solid keeps its top height; one whose
//! bottom is above the floor stands on the floor in the scene (the 2.5-D format has no
//! floating solids), with a warning; one entirely below the floor is dropped, counted.
//!
//! What is skipped, each kind counted in [`ImportReport::skipped`] and in the warnings:
//! collision meshes and other geometry (spheres, heightmaps, polylines), lights, plugins,
//! `<include>`s (their `model://` URIs are not resolved), actors and non-static models. A
//! `<plane>` collision is the ground and becomes the scene's floor. The `<state>` section
//! (poses of a saved simulation) is not read: the models' own poses are used.
//!
//! XML is read with `roxmltree`, which keeps every node's position so that a bad number or a
//! missing element is reported with its file and line ([`InputError`], exit code 2), as is
//! XML that is malformed or not SDF at all.

use std::collections::BTreeMap;
use std::path::Path;

use roxmltree::{Document, Node};

use super::format::{Obstacle, SCENE_FORMAT_VERSION, SceneFile, StartPose};
use crate::error::InputError;

/// A solid whose bottom is higher than this above the floor is "floating", metres.
const FLOOR_TOLERANCE_M: f64 = 1e-3;
/// A roll or pitch smaller than this (radians) counts as zero.
const TILT_TOLERANCE_RAD: f64 = 1e-6;

/// What an import made and what it left out.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ImportReport {
    /// Box collisions imported.
    pub boxes: usize,
    /// Cylinder collisions imported.
    pub cylinders: usize,
    /// What was skipped, by kind (e.g. `mesh`, `light`, `plugin`), with its count.
    pub skipped: BTreeMap<String, usize>,
    /// Warnings about what was imported but changed (roll or pitch ignored, a floating
    /// solid put on the floor), each naming its line.
    pub notes: Vec<String>,
}

impl ImportReport {
    fn skip(&mut self, what: &str) {
        *self.skipped.entry(what.to_string()).or_default() += 1;
    }

    /// Every warning, one line each: the skipped kinds with their counts, then the notes.
    pub fn warnings(&self) -> Vec<String> {
        let mut out: Vec<String> = self
            .skipped
            .iter()
            .map(|(what, n)| format!("skipped {n} × {what}"))
            .collect();
        out.extend(self.notes.iter().cloned());
        out
    }
}

/// An imported world: the scene file and the report.
#[derive(Debug, Clone, PartialEq)]
pub struct GazeboImport {
    pub file: SceneFile,
    pub report: ImportReport,
}

/// Whether a path names a Gazebo world (extension `.world` or `.sdf`).
pub fn is_gazebo_world(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("world") || e.eq_ignore_ascii_case("sdf"))
}

/// Reads and imports a world file; the scene's start is `start` (an SDF world has none).
pub fn load_world(path: &Path, start: StartPose) -> Result<GazeboImport, InputError> {
    let text = crate::error::read_text(path, "Gazebo world")?;
    import_world(&text, path, start)
}

impl GazeboImport {
    /// The scene as RON text, with a comment naming its source and what was skipped; it
    /// reloads ([`super::Scene::parse`]) to the same solids.
    pub fn to_ron(&self, source: &Path) -> Result<String, String> {
        let body = ron::ser::to_string_pretty(
            &self.file,
            ron::ser::PrettyConfig::new()
                .depth_limit(2)
                .indentor("    ".to_string()),
        )
        .map_err(|e| format!("cannot write RON: {e}"))?;
        let mut text = format!(
            "// Imported by `blendchair import gazebo` from {}.\n\
             // Units: metres and degrees. World frame: x east, y north. Format: scenes/README.md.\n",
            source.display()
        );
        for w in self.report.warnings() {
            text.push_str(&format!("// {w}\n"));
        }
        text.push_str(&body);
        text.push('\n');
        Ok(text)
    }
}

/// A pose in the plane with a height: what composing SDF poses keeps.
#[derive(Debug, Clone, Copy, Default)]
struct Pose {
    x: f64,
    y: f64,
    z: f64,
    yaw: f64,
}

impl Pose {
    /// `child` (given in this pose's frame) in this pose's parent frame.
    fn then(self, child: Pose) -> Pose {
        let (s, c) = self.yaw.sin_cos();
        Pose {
            x: self.x + c * child.x - s * child.y,
            y: self.y + s * child.x + c * child.y,
            z: self.z + child.z,
            yaw: self.yaw + child.yaw,
        }
    }
}

struct Importer<'a> {
    path: &'a Path,
    doc: &'a Document<'a>,
    obstacles: Vec<Obstacle>,
    report: ImportReport,
}

/// Imports world text; `path` names the file in errors and the scene (its stem).
pub fn import_world(text: &str, path: &Path, start: StartPose) -> Result<GazeboImport, InputError> {
    let doc = Document::parse(text).map_err(|e| {
        let p = e.pos();
        InputError::at(
            path,
            format!("line {}, column {}", p.row, p.col),
            format!("malformed XML: {e}"),
        )
    })?;
    let root = doc.root_element();
    let mut im = Importer {
        path,
        doc: &doc,
        obstacles: Vec::new(),
        report: ImportReport::default(),
    };
    if root.tag_name().name() != "sdf" {
        return Err(im.error(
            root,
            format!(
                "not an SDF world: the root element is <{}>, expected <sdf>",
                root.tag_name().name()
            ),
        ));
    }
    let mut worlds = root.children().filter(|n| n.has_tag_name("world"));
    let Some(world) = worlds.next() else {
        return Err(im.error(root, "the <sdf> element holds no <world>".to_string()));
    };
    let extra_worlds = worlds.count();
    if extra_worlds > 0 {
        im.report.notes.push(format!(
            "{extra_worlds} more <world> element(s) after the first were not read"
        ));
    }
    for child in world.children().filter(Node::is_element) {
        match child.tag_name().name() {
            "model" => im.model(child, Pose::default(), false)?,
            "light" => im.report.skip("light"),
            "plugin" => im.report.skip("plugin"),
            "include" => im.report.skip("include (model:// URIs are not resolved)"),
            "actor" => im.report.skip("actor"),
            "population" => im.report.skip("population"),
            // Physics, scene, GUI, gravity, the saved `<state>`…: nothing to build.
            _ => {}
        }
    }
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "gazebo-world".into());
    let file = SceneFile {
        version: SCENE_FORMAT_VERSION,
        description: format!(
            "imported from the Gazebo world {} ({} boxes, {} cylinders)",
            path.display(),
            im.report.boxes,
            im.report.cylinders
        ),
        name,
        walls: Vec::new(),
        obstacles: im.obstacles,
        start,
        target_doorway: None,
    };
    Ok(GazeboImport {
        file,
        report: im.report,
    })
}

impl Importer<'_> {
    fn line(&self, node: Node) -> String {
        let p = self.doc.text_pos_at(node.range().start);
        format!("line {}, column {}", p.row, p.col)
    }

    fn error(&self, node: Node, message: String) -> InputError {
        InputError::at(self.path, self.line(node), message)
    }

    /// A model and what it holds, `parent` being the pose of the frame it is given in.
    fn model(&mut self, model: Node, parent: Pose, parent_static: bool) -> Result<(), InputError> {
        let is_static = parent_static
            || match child(model, "static") {
                Some(s) => self.boolean(s)?,
                None => false,
            };
        if !is_static {
            self.report.skip("non-static model");
            return Ok(());
        }
        let pose = parent.then(self.pose_of(model)?);
        for c in model.children().filter(Node::is_element) {
            match c.tag_name().name() {
                "link" => self.link(c, pose)?,
                "model" => self.model(c, pose, true)?,
                "plugin" => self.report.skip("plugin"),
                "include" => self.report.skip("include (model:// URIs are not resolved)"),
                _ => {}
            }
        }
        Ok(())
    }

    fn link(&mut self, link: Node, model: Pose) -> Result<(), InputError> {
        let pose = model.then(self.pose_of(link)?);
        for c in link.children().filter(Node::is_element) {
            match c.tag_name().name() {
                "collision" => self.collision(c, pose)?,
                "light" => self.report.skip("light"),
                "plugin" => self.report.skip("plugin"),
                "sensor" => self.report.skip("sensor"),
                _ => {}
            }
        }
        Ok(())
    }

    fn collision(&mut self, collision: Node, link: Pose) -> Result<(), InputError> {
        let pose = link.then(self.pose_of(collision)?);
        let Some(geometry) = child(collision, "geometry") else {
            return Err(self.error(collision, "a <collision> without <geometry>".into()));
        };
        let Some(shape) = geometry.children().find(Node::is_element) else {
            return Err(self.error(geometry, "an empty <geometry>".into()));
        };
        let (footprint, length) = match shape.tag_name().name() {
            "box" => {
                let size = self.numbers(self.required(shape, "size")?, 3)?;
                (Shape::Box(size[0], size[1]), size[2])
            }
            "cylinder" => {
                let radius = self.numbers(self.required(shape, "radius")?, 1)?[0];
                let length = self.numbers(self.required(shape, "length")?, 1)?[0];
                (Shape::Cylinder(radius), length)
            }
            // The ground: the scene's floor.
            "plane" => return Ok(()),
            "mesh" => {
                self.report.skip("mesh");
                return Ok(());
            }
            other => {
                self.report.skip(other);
                return Ok(());
            }
        };
        let bottom = pose.z - length * 0.5;
        let top = pose.z + length * 0.5;
        if top <= 0.0 {
            self.report.skip("solid below the floor");
            return Ok(());
        }
        if bottom > FLOOR_TOLERANCE_M {
            self.report.notes.push(format!(
                "{}: the solid's bottom is {bottom:.3} m above the floor; it stands on the floor in the scene",
                self.line(collision)
            ));
        }
        let center = (pose.x as f32, pose.y as f32);
        let height = top as f32;
        self.obstacles.push(match footprint {
            Shape::Box(sx, sy) => {
                self.report.boxes += 1;
                Obstacle::Box {
                    center,
                    size: (sx as f32, sy as f32),
                    yaw_deg: wrap_deg(pose.yaw.to_degrees()) as f32,
                    height,
                }
            }
            Shape::Cylinder(r) => {
                self.report.cylinders += 1;
                Obstacle::Cylinder {
                    center,
                    radius: r as f32,
                    height,
                }
            }
        });
        Ok(())
    }

    /// The `<pose>` directly inside `node` (identity without one); roll and pitch ignored
    /// with a note when non-zero.
    fn pose_of(&mut self, node: Node) -> Result<Pose, InputError> {
        let Some(p) = child(node, "pose") else {
            return Ok(Pose::default());
        };
        for attr in ["frame", "relative_to"] {
            if let Some(f) = p.attribute(attr).filter(|f| !f.is_empty()) {
                self.report.notes.push(format!(
                    "{}: pose {attr}='{f}' is read as relative to its parent element",
                    self.line(p)
                ));
            }
        }
        let v = self.numbers(p, 6)?;
        if v[3].abs() > TILT_TOLERANCE_RAD || v[4].abs() > TILT_TOLERANCE_RAD {
            self.report.notes.push(format!(
                "{}: roll {} and pitch {} rad ignored (solids stay upright)",
                self.line(p),
                v[3],
                v[4]
            ));
        }
        Ok(Pose {
            x: v[0],
            y: v[1],
            z: v[2],
            yaw: v[5],
        })
    }

    fn required<'a, 'i>(&self, node: Node<'a, 'i>, name: &str) -> Result<Node<'a, 'i>, InputError> {
        child(node, name).ok_or_else(|| {
            self.error(
                node,
                format!("<{}> needs a <{name}>", node.tag_name().name()),
            )
        })
    }

    /// Exactly `n` finite numbers separated by white space in `node`'s text.
    fn numbers(&self, node: Node, n: usize) -> Result<Vec<f64>, InputError> {
        let text = node.text().unwrap_or("");
        let what = node.tag_name().name();
        let v: Vec<f64> = text
            .split_whitespace()
            .map(|t| t.parse::<f64>().ok().filter(|x| x.is_finite()))
            .collect::<Option<_>>()
            .ok_or_else(|| {
                self.error(
                    node,
                    format!(
                        "<{what}> holds `{}`, expected {n} finite numbers",
                        text.trim()
                    ),
                )
            })?;
        if v.len() != n {
            return Err(self.error(
                node,
                format!("<{what}> holds {} numbers, expected {n}", v.len()),
            ));
        }
        Ok(v)
    }

    fn boolean(&self, node: Node) -> Result<bool, InputError> {
        match node.text().unwrap_or("").trim() {
            "1" | "true" => Ok(true),
            "0" | "false" => Ok(false),
            other => Err(self.error(
                node,
                format!("<static> holds `{other}`, expected 1, 0, true or false"),
            )),
        }
    }
}

enum Shape {
    /// Full sizes along the collision frame's x and y.
    Box(f64, f64),
    Cylinder(f64),
}

fn child<'a, 'i>(node: Node<'a, 'i>, name: &str) -> Option<Node<'a, 'i>> {
    node.children().find(|c| c.has_tag_name(name))
}

/// An angle in degrees in (−180, 180].
fn wrap_deg(d: f64) -> f64 {
    let w = d.rem_euclid(360.0);
    if w > 180.0 { w - 360.0 } else { w }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poses_compose_in_the_plane() {
        let model = Pose {
            x: 1.0,
            y: 2.0,
            z: 0.5,
            yaw: std::f64::consts::FRAC_PI_2,
        };
        let p = model.then(Pose {
            x: 1.0,
            y: 0.0,
            z: 0.25,
            yaw: 0.1,
        });
        assert!((p.x - 1.0).abs() < 1e-12 && (p.y - 3.0).abs() < 1e-12);
        assert!((p.z - 0.75).abs() < 1e-12);
        assert!((p.yaw - (std::f64::consts::FRAC_PI_2 + 0.1)).abs() < 1e-12);
    }

    #[test]
    fn angles_wrap() {
        assert_eq!(wrap_deg(270.0), -90.0);
        assert_eq!(wrap_deg(180.0), 180.0);
        assert_eq!(wrap_deg(-30.0), -30.0);
    }
}
