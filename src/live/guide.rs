//! Guided recording: the paper's demonstration protocol (Sec. IV-C) as targets per door.
//!
//! "The demonstrations are given at both moderate and slow translational speeds" and "6 per
//! door configuration" (Sec. IV-C and V): each scene of the session's set has a target
//! ([`GuideParams::per_scene`], 6 by default) split evenly over the speed classes
//! ([`GuideParams::classes`], slow and moderate by default; the first classes get the
//! remainder of an odd split).
//!
//! What counts is what is on disk: every complete demonstration in the recording directory
//! (its sidecar's `scene` and `speed_class`), so those recorded in earlier sessions count and
//! a discarded one (deleted, or moved to `discarded/`, which is not read) does not. The
//! session recounts after each keep and each undo ([`Guide::recount`]); a `mixed` one, or one
//! of a scene outside the set, counts towards nothing.
//!
//! The next target ([`Guide::next`]) is the scene being driven while it needs
//! demonstrations, otherwise the first scene after it in the set (wrapping) that does; within
//! a scene, the class furthest from its target (ties: the order of `classes`), so the classes
//! alternate: slow, moderate, slow, …

use std::collections::HashMap;
use std::path::Path;

use crate::InputError;
use crate::learning::demo::{SpeedClass, load_meta};

/// Demonstrations per door configuration in the paper's data set (Sec. V: "6 per door
/// configuration, assembled into a single dataset").
pub const DEFAULT_DEMOS_PER_SCENE: usize = 6;

/// The protocol's targets.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GuideParams {
    /// Demonstrations each scene needs ([`DEFAULT_DEMOS_PER_SCENE`]).
    pub per_scene: usize,
    /// The speed classes they are split over, in the order they are asked for (Sec. IV-C:
    /// slow and moderate).
    pub classes: Vec<SpeedClass>,
}

impl Default for GuideParams {
    /// Six per scene, half slow, half moderate.
    fn default() -> Self {
        Self {
            per_scene: DEFAULT_DEMOS_PER_SCENE,
            classes: vec![SpeedClass::Slow, SpeedClass::Moderate],
        }
    }
}

/// What to record next.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Target {
    /// The scene's index in the set.
    pub scene_index: usize,
    /// The scene's name.
    pub scene: String,
    /// The speed to drive it at.
    pub class: SpeedClass,
    /// Which demonstration of the scene this is (1-based): the scene's counted ones + 1.
    pub ordinal: usize,
    /// The scene's target.
    pub of: usize,
}

/// Where the protocol stands.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Next {
    /// Record this.
    Record(Target),
    /// Every scene has its demonstrations.
    Complete,
}

/// The protocol's counts over a scene set.
#[derive(Debug, Clone)]
pub struct Guide {
    params: GuideParams,
    scenes: Vec<String>,
    /// Complete demonstrations per (scene, class).
    counts: HashMap<(String, SpeedClass), usize>,
}

impl Guide {
    /// A guide over the scenes named `scenes` (in the set's order), nothing counted yet.
    pub fn new(params: GuideParams, scenes: Vec<String>) -> Self {
        Self {
            params,
            scenes,
            counts: HashMap::new(),
        }
    }

    /// The targets.
    pub fn params(&self) -> &GuideParams {
        &self.params
    }

    /// Counts the complete demonstrations in `dir` afresh (a missing directory holds none).
    /// Returns the sidecars that could not be read; they count towards nothing.
    pub fn recount(&mut self, dir: &Path) -> Vec<InputError> {
        self.counts.clear();
        let mut problems = Vec::new();
        let Ok(entries) = std::fs::read_dir(dir) else {
            return problems;
        };
        let mut csvs: Vec<_> = entries
            .flatten()
            .map(|e| e.path())
            .filter(|p| {
                p.is_file()
                    && p.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv"))
                    && !p
                        .file_name()
                        .is_some_and(|n| n.to_string_lossy().starts_with('.'))
            })
            .collect();
        csvs.sort();
        for csv in csvs {
            match load_meta(&csv) {
                Ok(m) if m.complete => self.add(&m.scene, m.speed_class),
                Ok(_) => {}
                Err(e) => problems.push(e),
            }
        }
        problems
    }

    /// Counts one more demonstration of `scene` at `class`.
    pub fn add(&mut self, scene: &str, class: SpeedClass) {
        *self.counts.entry((scene.to_string(), class)).or_default() += 1;
    }

    /// The demonstrations counted of `scene` at `class` (beyond its target too).
    pub fn count(&self, scene: &str, class: SpeedClass) -> usize {
        self.counts
            .get(&(scene.to_string(), class))
            .copied()
            .unwrap_or(0)
    }

    /// The target of `class` in each scene: its share of [`GuideParams::per_scene`] (0 for a
    /// class not in [`GuideParams::classes`]).
    pub fn class_target(&self, class: SpeedClass) -> usize {
        let n = self.params.classes.len().max(1);
        match self.params.classes.iter().position(|&c| c == class) {
            Some(i) => self.params.per_scene / n + usize::from(i < self.params.per_scene % n),
            None => 0,
        }
    }

    /// The demonstrations of `scene` that count towards its target (each class up to its
    /// share).
    pub fn done(&self, scene: &str) -> usize {
        self.params
            .classes
            .iter()
            .map(|&c| self.count(scene, c).min(self.class_target(c)))
            .sum()
    }

    /// The class `scene` needs next, `None` when its targets are met.
    pub fn class_for(&self, scene: &str) -> Option<SpeedClass> {
        self.params
            .classes
            .iter()
            .copied()
            .filter(|&c| self.count(scene, c) < self.class_target(c))
            .min_by_key(|&c| self.count(scene, c))
    }

    /// What to record next while the scene at `current` of the set is driven.
    pub fn next(&self, current: usize) -> Next {
        let n = self.scenes.len();
        (0..n)
            .map(|k| (current + k) % n.max(1))
            .find_map(|i| {
                let scene = &self.scenes[i];
                self.class_for(scene).map(|class| {
                    Next::Record(Target {
                        scene_index: i,
                        scene: scene.clone(),
                        class,
                        ordinal: self.done(scene) + 1,
                        of: self.params.per_scene,
                    })
                })
            })
            .unwrap_or(Next::Complete)
    }

    /// The HUD's line: `GUIDE next: wall_left, moderate, 2 of 6` (with `(page down)` when the
    /// target is another scene), or `GUIDE protocol complete`.
    pub fn hud_line(&self, current: usize) -> String {
        match self.next(current) {
            Next::Record(t) => format!(
                "GUIDE next: {}, {}, {} of {}{}",
                t.scene,
                t.class.name(),
                t.ordinal,
                t.of,
                if t.scene_index == current {
                    ""
                } else {
                    " (page up/down)"
                }
            ),
            Next::Complete => format!(
                "GUIDE protocol complete ({} scenes × {})",
                self.scenes.len(),
                self.params.per_scene
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use SpeedClass::{Mixed, Moderate, Slow};

    fn guide(per_scene: usize) -> Guide {
        Guide::new(
            GuideParams {
                per_scene,
                ..GuideParams::default()
            },
            vec!["a".into(), "b".into()],
        )
    }

    #[test]
    fn classes_alternate_and_split_the_target() {
        let mut g = guide(5);
        assert_eq!((g.class_target(Slow), g.class_target(Moderate)), (3, 2));
        assert_eq!(g.class_target(Mixed), 0);
        let mut asked = Vec::new();
        while let Next::Record(t) = g.next(0) {
            if t.scene != "a" {
                break;
            }
            asked.push((t.class, t.ordinal));
            g.add("a", t.class);
        }
        assert_eq!(
            asked,
            [
                (Slow, 1),
                (Moderate, 2),
                (Slow, 3),
                (Moderate, 4),
                (Slow, 5)
            ]
        );
        // Extra demonstrations of a met class do not fill another class.
        g.add("b", Slow);
        g.add("b", Slow);
        g.add("b", Slow);
        g.add("b", Slow);
        g.add("b", Mixed);
        assert_eq!(g.done("b"), 3);
        let Next::Record(t) = g.next(0) else {
            panic!("b needs moderate ones")
        };
        assert_eq!((t.scene.as_str(), t.class, t.ordinal), ("b", Moderate, 4));
        assert!(
            g.hud_line(0).ends_with("(page up/down)"),
            "{}",
            g.hud_line(0)
        );
        g.add("b", Moderate);
        g.add("b", Moderate);
        assert_eq!(g.next(1), Next::Complete);
        assert_eq!(g.hud_line(1), "GUIDE protocol complete (2 scenes × 5)");
    }

    #[test]
    fn the_next_scene_is_searched_from_the_current_one_and_wraps() {
        let mut g = Guide::new(
            GuideParams {
                per_scene: 1,
                classes: vec![Slow],
            },
            vec!["a".into(), "b".into(), "c".into()],
        );
        g.add("b", Slow);
        let scene = |n: Next| match n {
            Next::Record(t) => t.scene,
            Next::Complete => "-".into(),
        };
        assert_eq!(scene(g.next(1)), "c");
        assert_eq!(scene(g.next(2)), "c");
        g.add("c", Slow);
        assert_eq!(scene(g.next(1)), "a", "wraps around");
    }
}
