//! rapier2d: the scene's solids as fixed colliders, the chair as a velocity-driven
//! dynamic body, contacts turned into collision events, and exact clearance.

use bevy_ecs::prelude::Resource;
use glam::Vec2;
use rapier2d::parry::shape::{Cuboid, SharedShape};
use rapier2d::prelude::*;

use crate::chair::ChairParams;
use crate::geom::Pose2;
use crate::scene::{Scene, Solid};
use crate::sim::SimError;

/// A scene solid as physics sees it.
pub struct PhysicsSolid {
    /// Index into `Scene::solids`.
    pub solid: usize,
    pub collider: ColliderHandle,
    pub shape: SharedShape,
    pub center: Vec2,
    pub aabb: (Vec2, Vec2),
}

/// All rapier state of one simulation.
#[derive(Resource)]
pub struct Physics {
    pub world: PhysicsWorld,
    pub chair_body: RigidBodyHandle,
    pub chair_collider: ColliderHandle,
    pub chair_shape: Cuboid,
    /// The solids that reach into the chair's height band (lintels above it are absent).
    pub solids: Vec<PhysicsSolid>,
}

impl Physics {
    /// Builds the physics world for a scene with the chair at `start`; a solid whose
    /// footprint parry cannot build (never one of a validated scene) is a
    /// [`SimError::Scene`].
    pub fn new(
        scene: &Scene,
        chair: &ChairParams,
        start: Pose2,
        dt: f32,
    ) -> Result<Self, SimError> {
        let mut world = PhysicsWorld::new();
        world.gravity = Vec2::ZERO;
        world.integration_parameters.dt = dt;
        let mut solids = Vec::new();
        for (i, s) in scene
            .solids
            .iter()
            .enumerate()
            .filter(|(_, s)| s.overlaps_band(0.0, chair.height))
        {
            let (shape, center) = s
                .shape()
                .map_err(|why| SimError::Scene(format!("solid {i} ({:?}): {why}", s.kind)))?;
            let collider = ColliderBuilder::new(shape.clone())
                .translation(center)
                .user_data(i as u128)
                .build();
            let collider = world.colliders.insert(collider);
            solids.push(PhysicsSolid {
                solid: i,
                collider,
                shape,
                center,
                aabb: Solid::aabb(s),
            });
        }
        let body = RigidBodyBuilder::dynamic()
            .translation(start.position())
            .rotation(start.theta)
            .can_sleep(false)
            .ccd_enabled(true)
            .build();
        let chair_shape = Cuboid::new(chair.half_extents());
        // About 150 kg of chair and user over its footprint.
        let density = 150.0 / (chair.length * chair.width);
        let collider = ColliderBuilder::cuboid(chair.half_extents().x, chair.half_extents().y)
            .density(density)
            .friction(0.0)
            .build();
        let (chair_body, chair_collider) = world.insert(body, collider);
        // Build the broad phase now, so that ray casts on the first tick already see the scene.
        world.detect_collisions(&(), &());
        Ok(Self {
            world,
            chair_body,
            chair_collider,
            chair_shape,
            solids,
        })
    }

    /// The chair body's pose.
    pub fn chair_pose(&self) -> Pose2 {
        let p = self.world.bodies[self.chair_body].position();
        Pose2::new(p.translation.x, p.translation.y, p.rotation.angle())
    }

    /// Drives the chair body at (v, ω) in its own frame for the next step (no side slip).
    pub fn set_chair_twist(&mut self, v: f32, omega: f32) {
        let pose = self.chair_pose();
        let body = &mut self.world.bodies[self.chair_body];
        body.set_linvel(pose.forward() * v, true);
        body.set_angvel(omega, true);
    }

    /// One physics step.
    pub fn step(&mut self) {
        self.world.step();
    }

    /// Solids the chair footprint at `pose` touches (exact distance within `tolerance`
    /// metres), with the world position of the contact.
    ///
    /// Exact parry distances rather than rapier's contact manifolds: rapier's manifolds hold
    /// speculative contacts up to its prediction distance (2 cm) and its solver stops the
    /// body at a small positive separation, so neither "has contact" nor a manifold point's
    /// `dist` says reliably whether the chair touched the wall.
    pub fn touching(&self, pose: Pose2, tolerance: f32) -> Vec<(usize, Vec2)> {
        let iso = Pose::new(pose.position(), pose.theta);
        let mut out = Vec::new();
        for s in self.near(pose, tolerance) {
            let other = Pose::from_translation(s.center);
            if let Ok(Some(c)) = rapier2d::parry::query::contact(
                &iso,
                &self.chair_shape,
                &other,
                s.shape.as_ref(),
                tolerance,
            ) {
                out.push((s.solid, (c.point1 + c.point2) * 0.5));
            }
        }
        out
    }

    /// The solids whose bounds come within `margin` of the chair's bounding circle.
    fn near(&self, pose: Pose2, margin: f32) -> impl Iterator<Item = &PhysicsSolid> {
        let r = self.chair_shape.half_extents.length() + margin;
        let (lo, hi) = (
            pose.position() - Vec2::splat(r),
            pose.position() + Vec2::splat(r),
        );
        self.solids.iter().filter(move |s| {
            !(s.aabb.1.x < lo.x || s.aabb.0.x > hi.x || s.aabb.1.y < lo.y || s.aabb.0.y > hi.y)
        })
    }

    /// Exact distance from the chair footprint at `pose` to the nearest solid, looking no
    /// further than `horizon` metres (returns `horizon` when nothing is that close).
    pub fn clearance(&self, pose: Pose2, horizon: f32) -> f32 {
        let iso = Pose::new(pose.position(), pose.theta);
        let mut best = horizon;
        for s in self.near(pose, horizon) {
            if let Ok(d) = rapier2d::parry::query::distance(
                &iso,
                &self.chair_shape,
                &Pose::from_translation(s.center),
                s.shape.as_ref(),
            ) {
                best = best.min(d.distance);
            }
        }
        best
    }

    /// Casts a 2-D ray against the solids that `keep` accepts (by scene solid index);
    /// returns the distance to the first hit within `max_range`.
    pub fn cast_ray(
        &self,
        origin: Vec2,
        dir: Vec2,
        max_range: f32,
        keep: &dyn Fn(usize) -> bool,
    ) -> Option<f32> {
        let pred = |_h: ColliderHandle, c: &Collider| keep(c.user_data as usize);
        let filter = QueryFilter::default()
            .exclude_rigid_body(self.chair_body)
            .predicate(&pred);
        let qp = self.world.query_pipeline_with_filter(filter);
        qp.cast_ray(&Ray::new(origin, dir), max_range, true)
            .map(|(_, toi)| toi)
    }
}
