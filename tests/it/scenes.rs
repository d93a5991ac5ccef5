//! Scene loading and validation.

use blendchair::scene::Scene;

const PAPER_SCENES: [&str; 4] = ["open_doorway", "wall_left", "wall_right", "hallway"];

#[test]
fn the_four_paper_scenes_load_with_a_realistic_doorway() {
    for name in PAPER_SCENES {
        let s = Scene::load(format!("scenes/{name}.ron")).unwrap();
        let t = s.truth.expect("paper scenes name their doorway");
        assert!(
            (0.81..=0.91).contains(&t.width),
            "{name}: door width {}",
            t.width
        );
        assert!(!t.closed);
        // The normal points away from the start, into the doorway.
        assert!(t.normal.dot(t.center - s.start.position()) > 0.0);
        assert!(
            s.solids
                .iter()
                .any(|x| x.kind == blendchair::scene::SolidKind::Lintel)
        );
    }
}
