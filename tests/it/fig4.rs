//! Fig. 4 reproduced (`blendchair fig4`, `eval::fig4`): the PNGs are written, readable and
//! follow σ — a model wider on the left draws wedges wider on the left, and the σ maps'
//! colours change where σ does — and bad input exits 2 and writes nothing.

use std::path::Path;
use std::sync::Arc;

use blendchair::eval::fig4::{self, Fig4Config, Fig4Error};
use blendchair::scene::Scene;

/// The binary's exit code and stderr.
fn blendchair(args: &[&str]) -> (i32, String) {
    let (code, _, err) = crate::cli::blendchair(args);
    (code, err)
}

/// A decoded RGB PNG: (width, height, bytes).
fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn pixel(img: &(u32, u32, Vec<u8>), x: u32, y: u32) -> [u8; 3] {
    let o = ((y * img.0 + x) * 3) as usize;
    [img.2[o], img.2[o + 1], img.2[o + 2]]
}

/// A wedge's translucent blue, over white, grey or a wall.
fn is_wedge_blue([r, g, b]: [u8; 3]) -> bool {
    b as i32 > r as i32 + 40 && b as i32 > g as i32 + 20
}

fn wall_right() -> Arc<Scene> {
    Arc::new(Scene::load("scenes/wall_right.ron").unwrap())
}

#[test]
fn fig4_command_writes_two_readable_pngs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fig4");
    let (code, err) = blendchair(&[
        "fig4",
        "--model",
        "assets/model.json",
        "--scene",
        "scenes/wall_right.ron",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    for name in [fig4::WEDGES_FILE, fig4::SIGMA_MAPS_FILE] {
        let img = decode(&out.join(name));
        assert!(img.0 >= 600 && img.1 >= 600, "{name}: {}×{}", img.0, img.1);
        let n = (img.0 * img.1) as usize;
        let non_white = img.2.chunks(3).filter(|p| p != &[255, 255, 255]).count();
        assert!(
            non_white > n / 5,
            "{name}: only {non_white} of {n} pixels drawn"
        );
        let colours: std::collections::HashSet<&[u8]> = img.2.chunks(3).collect();
        assert!(colours.len() > 20, "{name}: {} colours", colours.len());
    }
    let wedges = decode(&out.join(fig4::WEDGES_FILE));
    assert!(
        wedges
            .2
            .chunks(3)
            .filter(|p| is_wedge_blue([p[0], p[1], p[2]]))
            .count()
            > 2_000,
        "wedges drawn"
    );
}

/// Wedge-blue pixels of the written wedge figure on the left and on the right of the heading
/// of the wedge each belongs to.
fn left_right_pixels(out: &fig4::Fig4Output) -> (usize, usize) {
    let img = decode(&out.files[0]);
    let (mut left, mut right) = (0, 0);
    for y in 0..img.1 {
        for x in 0..img.0 {
            if !is_wedge_blue(pixel(&img, x, y)) {
                continue;
            }
            let p = out.view.to_world(x, y);
            let nearest = out
                .wedges
                .iter()
                .map(|w| (w.sample.pose, p - w.sample.pose.position()))
                .filter(|(pose, d)| {
                    d.length() <= fig4::WEDGE_RADIUS_M * 1.2 && d.dot(pose.forward()) > -0.02
                })
                .min_by(|a, b| a.1.length().total_cmp(&b.1.length()));
            if let Some((pose, d)) = nearest {
                let side = pose.forward().perp_dot(d);
                if side > 0.01 {
                    left += 1;
                } else if side < -0.01 {
                    right += 1;
                }
            }
        }
    }
    (left, right)
}

#[test]
fn fig4_wedges_are_wider_on_the_side_with_the_larger_sigma() {
    let scene = wall_right();
    let config = Fig4Config::default();
    let dir = tempfile::tempdir().unwrap();
    let wide_left = |_: [f32; 4]| [0.25f32, 0.02];
    let out = fig4::write_fig4(&wide_left, &scene, &config, dir.path()).unwrap();
    assert!(
        out.trace.reached_goal && out.wedges.len() >= 5,
        "{:?}",
        out.wedges.len()
    );
    let (l, r) = left_right_pixels(&out);
    assert!(l > 3 * r && l > 1_000, "wide left: {l} left vs {r} right");

    let wide_right = |_: [f32; 4]| [0.02f32, 0.25];
    let out = fig4::write_fig4(&wide_right, &scene, &config, dir.path()).unwrap();
    let (l2, r2) = left_right_pixels(&out);
    assert!(
        r2 > 3 * l2 && r2 > 1_000,
        "wide right: {l2} left vs {r2} right"
    );
    // Same σ in total, mirrored: about the same area.
    assert!((l as f32 / r2 as f32 - 1.0).abs() < 0.2, "{l} vs {r2}");
}

#[test]
fn fig4_wedges_query_the_model_with_the_sensed_features() {
    let scene = wall_right();
    let config = Fig4Config::default();
    let trace = fig4::trace_doorway_path(&scene, &config).unwrap();
    let seen = std::cell::RefCell::new(Vec::new());
    let sigma = |x: [f32; 4]| {
        seen.borrow_mut().push(x);
        [x[0] * 0.1, x[2] * 0.1]
    };
    let wedges = fig4::wedges(&sigma, &trace, &config);
    assert_eq!(seen.borrow().len(), wedges.len());
    for (w, q) in wedges.iter().zip(seen.borrow().iter()) {
        assert_eq!(w.sample.query(), *q);
        assert_eq!(w.sigma, [q[0] * 0.1, q[2] * 0.1]);
        assert_eq!(w.half_left, fig4::half_angle(w.sigma[0], 3.0));
    }
    // In the doorway both jambs are near: some wedge sees d_l and d_r under 0.3 m.
    assert!(
        wedges
            .iter()
            .any(|w| w.sample.features[0] < 0.3 && w.sample.features[2] < 0.3),
        "{:?}",
        wedges.iter().map(|w| w.sample.features).collect::<Vec<_>>()
    );
    assert!(!trace.costmap.is_empty(), "the costmap seen is drawn");
}

#[test]
fn fig4_sigma_map_colours_differ_where_sigma_differs() {
    let config = Fig4Config::default();
    // σ_l grows with d_l and v_x, not with d_r; σ_r is constant.
    let sigma = |x: [f32; 4]| [x[0] * x[3], 0.2f32];
    let img = fig4::draw_sigma_maps(&sigma, &config).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("maps.png");
    std::fs::write(&path, img.encode_png().unwrap()).unwrap();
    let img = decode(&path);
    let at = |row, col, i, j| {
        let (x, y) = fig4::map_cell_px(row, col, i, j);
        pixel(&img, x, y)
    };
    let last = fig4::MAP_CELLS - 1;
    // σ_l panel: along d_l the colour changes, along d_r it does not.
    assert_ne!(at(1, 0, 0, 5), at(1, 0, last, 5));
    assert_eq!(at(1, 0, 20, 0), at(1, 0, 20, last));
    // The two speeds differ.
    assert_ne!(at(0, 0, last, 5), at(1, 0, last, 5));
    // σ_r panel: one colour everywhere, at both speeds.
    let c = at(0, 1, 0, 0);
    for (row, i, j) in [(0, last, last), (1, 0, last), (1, last, 0)] {
        assert_eq!(at(row, 1, i, j), c);
    }
    // The largest σ is the top of the scale.
    assert_eq!(
        at(1, 0, last, 0),
        fig4::sigma_colour(fig4::map_distance(last) * 0.6, 1.0)
    );
}

#[test]
fn fig4_with_a_bad_model_exits_2_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fig4");
    let junk = dir.path().join("junk.json");
    std::fs::write(&junk, "{ not a model").unwrap();
    for model in [dir.path().join("missing.json"), junk] {
        let (code, err) = blendchair(&[
            "fig4",
            "--model",
            model.to_str().unwrap(),
            "--scene",
            "scenes/wall_right.ron",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains(model.to_str().unwrap()), "{err}");
        assert!(!out.exists(), "nothing written");
    }
    let (code, err) = blendchair(&[
        "fig4",
        "--scene",
        "scenes/no_such.ron",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    let (code, err) = blendchair(&[
        "fig4",
        "--scene",
        "scenes/wall_right.ron",
        "--sigma-multiplier",
        "-1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(!out.exists(), "nothing written");
}

#[test]
fn fig4_refuses_a_scene_without_a_target_doorway() {
    let text = std::fs::read_to_string("scenes/wall_right.ron")
        .unwrap()
        .replace("target_doorway: Some(\"door\")", "target_doorway: None");
    let scene = Arc::new(Scene::parse(&text, "no_target.ron").unwrap());
    assert!(scene.truth.is_none());
    let dir = tempfile::tempdir().unwrap();
    let e =
        fig4::write_fig4(&|_| [0.1, 0.1], &scene, &Fig4Config::default(), dir.path()).unwrap_err();
    assert!(matches!(e, Fig4Error::Input(_)), "{e}");
    assert!(e.to_string().contains("no_target.ron"), "{e}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}
