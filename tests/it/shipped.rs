//! The shipped assets: 24 teacher demonstrations (6 per paper scene), and the model trained
//! from them, whose σ narrows where the teacher could show less.

use blendchair::learning::{Components, load_model, train_model};

#[test]
fn the_shipped_demonstrations_are_six_per_paper_scene_and_the_model_is_trained_from_them() {
    let demos = blendchair::learning::demo::load_demo_dir("assets/demos").unwrap();
    assert_eq!(demos.len(), 24);
    for scene in ["open_doorway", "wall_left", "wall_right", "hallway"] {
        assert_eq!(
            demos.iter().filter(|d| d.meta.scene == scene).count(),
            6,
            "{scene}"
        );
    }
    // Retraining with the recorded seed reproduces the shipped model.
    let trained = train_model(
        std::path::Path::new("assets/demos"),
        Components::Fixed(3),
        0,
    )
    .unwrap();
    let shipped = blendchair::learning::model::ModelFile::load("assets/model.json").unwrap();
    for (a, b) in trained.model.priors.iter().zip(&shipped.priors) {
        assert!(
            (a - b).abs() < 1e-6,
            "priors {:?} vs {:?}",
            trained.model.priors,
            shipped.priors
        );
    }
}

#[test]
fn shipped_sigma_is_smaller_in_the_doorway_than_in_open_space() {
    let gmr = load_model("assets/model.json", None).unwrap();
    let open_slow = gmr.query([2.0, 2.5, 2.0, 0.2]).sigma;
    let door_slow = gmr.query([0.15, 3.0, 0.15, 0.3]).sigma;
    let door_fast = gmr.query([0.15, 3.0, 0.15, 0.55]).sigma;
    for s in [open_slow, door_slow, door_fast] {
        assert!(s.iter().all(|v| v.is_finite() && *v >= 0.0));
    }
    for i in 0..2 {
        assert!(
            door_slow[i] < 0.9 * open_slow[i],
            "σ[{i}] in the door {door_slow:?} vs open {open_slow:?}"
        );
        assert!(
            door_fast[i] < 0.9 * open_slow[i],
            "σ[{i}] in the door at speed {door_fast:?} vs open and slow {open_slow:?}"
        );
    }
}
