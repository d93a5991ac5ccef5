//! Figures a paper can use (issue 19): every kind of figure — Fig. 5 time series, the
//! frontier, the learning curve, the Fig. 4 wedges and σ maps — is written as PNG with an SVG
//! beside it, and the SVG holds its axis labels (with units), tick numbers, legend and title
//! as text. The font is the one embedded from `assets/fonts/`: no system font is used.
//!
//! `BLENDCHAIR_FIGURES_OUT=DIR` keeps the files in DIR to look at.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use blendchair::eval::episode::Trace;
use blendchair::eval::fig4::{self, Fig4Config};
use blendchair::eval::figure;
use blendchair::eval::plot::{self, CurvePoint, FrontierSeries};
use blendchair::scene::{Scene, TaskPhase};

/// The folder the figures go to: `BLENDCHAIR_FIGURES_OUT` or a temporary one.
fn out_dir() -> (Option<tempfile::TempDir>, PathBuf) {
    match std::env::var_os("BLENDCHAIR_FIGURES_OUT") {
        Some(d) => {
            let d = PathBuf::from(d);
            std::fs::create_dir_all(&d).unwrap();
            (None, d)
        }
        None => {
            let t = tempfile::tempdir().unwrap();
            let p = t.path().to_path_buf();
            (Some(t), p)
        }
    }
}

/// The text of every `<text>` element of an SVG, trimmed.
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|chunk| {
            let body = &chunk[chunk.find('>')? + 1..];
            Some(body[..body.find("</text>")?].trim().to_string())
        })
        .collect()
}

/// Checks that `png` is a readable RGB PNG of a drawn figure and that the SVG beside it holds
/// every one of `labels` as a text element and at least `min_numbers` tick numbers; returns
/// the SVG's texts.
fn check_pair(png: &Path, labels: &[&str], min_numbers: usize) -> Vec<String> {
    let bytes = std::fs::read(png).unwrap();
    assert!(bytes.starts_with(b"\x89PNG"), "{}", png.display());
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    let inked = buf
        .chunks(3)
        .filter(|p| p[0] < 128 && p[1] < 128 && p[2] < 128)
        .count();
    assert!(inked > 2_000, "{}: {inked} dark pixels", png.display());
    let svg_file = figure::svg_path(png);
    assert_eq!(svg_file.extension().unwrap(), "svg");
    let svg = std::fs::read_to_string(&svg_file).unwrap();
    assert!(svg.starts_with("<svg"), "{}", svg_file.display());
    assert!(svg.contains(&format!("font-family=\"{}\"", figure::FONT_FAMILY)));
    let texts = svg_texts(&svg);
    for l in labels {
        assert!(
            texts.iter().any(|t| t == l),
            "{}: no <text> \"{l}\" in {texts:?}",
            svg_file.display()
        );
    }
    let numbers = texts.iter().filter(|t| t.parse::<f64>().is_ok()).count();
    assert!(
        numbers >= min_numbers,
        "{}: {numbers} tick numbers in {texts:?}",
        svg_file.display()
    );
    texts
}

/// A synthetic episode: 12 s, the three phases in turn, ω swinging, β dipping at the door.
fn trace(scale: f32) -> Trace {
    let n = 240;
    let t: Vec<f32> = (0..n).map(|i| i as f32 * 0.05).collect();
    Trace {
        user_omega: t.iter().map(|t| scale * (t * 0.9).sin()).collect(),
        exec_omega: t.iter().map(|t| 0.6 * scale * (t * 0.9).sin()).collect(),
        planner_omega: t.iter().map(|_| 0.0).collect(),
        beta: t
            .iter()
            .map(|&t| {
                if t < 0.5 {
                    f32::NAN
                } else {
                    1.0 - 0.6 * (-(t - 6.0).powi(2)).exp()
                }
            })
            .collect(),
        phase: t
            .iter()
            .map(|&t| match t {
                t if t < 5.0 => Some(TaskPhase::Approach),
                t if t < 8.0 => Some(TaskPhase::Entry),
                _ => Some(TaskPhase::Exit),
            })
            .collect(),
        t,
    }
}

#[test]
fn figures_fig5_is_png_and_svg_with_axes_legend_and_phases() {
    let (_keep, dir) = out_dir();
    let png = dir.join("fig5.png");
    let files = plot::fig5(
        &png,
        "Fig. 5: wall_right, cooperative",
        &trace(1.0),
        Some(&trace(0.8)),
    )
    .unwrap();
    assert_eq!(files, [png.clone(), dir.join("fig5.svg")]);
    let texts = check_pair(
        &png,
        &[
            "Fig. 5: wall_right, cooperative",
            "t (s)",
            "ω (rad/s)",
            "β (variance blender)",
            "approach",
            "entry",
            "exit",
            "ω user (commanded)",
            "ω executed, variance blender",
            "ω executed, distance blender",
        ],
        10,
    );
    // Time ticks cover the episode.
    for tick in ["0", "2", "10"] {
        assert!(texts.iter().any(|t| t == tick), "tick {tick}: {texts:?}");
    }
}

#[test]
fn figures_frontier_and_learning_curve_are_png_and_svg_with_axes() {
    let (_keep, dir) = out_dir();
    let series = [
        FrontierSeries {
            name: "variance".into(),
            color: [20, 20, 20],
            points: vec![(0.0, 0.8, 1.0), (0.1, 0.9, 2.0), (0.3, 0.95, 3.0)],
        },
        FrontierSeries {
            name: "distance".into(),
            color: [30, 150, 70],
            points: vec![(0.0, 0.5, 0.5), (0.2, 0.7, 1.0)],
        },
    ];
    let png = dir.join("frontier.png");
    plot::frontier(&png, "Equal safety", &series).unwrap();
    check_pair(
        &png,
        &[
            "Equal safety",
            "share of episodes colliding while blending",
            "mean authority",
            "variance",
            "distance",
        ],
        8,
    );
    let points: Vec<CurvePoint> = [1usize, 2, 4, 6]
        .iter()
        .map(|&n| CurvePoint {
            demos: n,
            success: Some((0.5 + 0.08 * n as f32, 0.4, 0.95)),
            authority: Some((0.6, 0.55, 0.65)),
            colliding: 0.1 / n as f32,
        })
        .collect();
    let png = dir.join("learning_curve.png");
    plot::learning_curve(&png, "C5: the learning curve", &points).unwrap();
    check_pair(
        &png,
        &[
            "C5: the learning curve",
            "demonstrations per scene",
            "share / authority",
            "success (share of episodes)",
            "mean authority",
        ],
        8,
    );
}

#[test]
fn figures_fig4_wedges_and_sigma_maps_are_png_and_svg_with_axes() {
    let (_keep, dir) = out_dir();
    let scene = Arc::new(Scene::load("scenes/wall_right.ron").unwrap());
    let sigma = |x: [f32; 4]| [0.1 + 0.1 * x[0], 0.1 + 0.1 * x[2]];
    let out = fig4::write_fig4(&sigma, &scene, &Fig4Config::default(), &dir).unwrap();
    let names: Vec<String> = out
        .files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "fig4_wedges.png",
            "fig4_sigma_maps.png",
            "fig4_wedges.svg",
            "fig4_sigma_maps.svg"
        ]
    );
    check_pair(
        &out.files[0],
        &["x (m)", "y (m)", "n", "σ_l", "rad/s", "heading"],
        20,
    );
    let texts = check_pair(
        &out.files[1],
        &["d_l (m)", "d_r (m)", "σ (rad/s)", "σ_l at v_x = 0.30 m/s"],
        20,
    );
    assert!(texts.iter().any(|t| t == "1"), "{texts:?}");
}

#[test]
fn figures_use_the_embedded_font() {
    // A TrueType file, shipped with its licence.
    assert_eq!(&figure::FONT_BYTES[..4], &[0, 1, 0, 0]);
    assert!(Path::new("assets/fonts/DejaVuSans-LICENSE.txt").is_file());
    // The bitmap gets glyphs from it: a title alone inks pixels.
    struct Title;
    impl figure::Figure for Title {
        fn size(&self) -> (u32, u32) {
            (200, 40)
        }
        fn draw<DB: plotters::prelude::DrawingBackend>(
            &self,
            root: &plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
        ) -> Result<(), String> {
            figure::label(root, "t (s) ω β σ", (4, 4), &figure::title())
        }
    }
    let r = figure::render(&Title).unwrap();
    let inked = r.rgb.chunks(3).filter(|p| p[0] < 128).count();
    assert!(inked > 100, "{inked}");
    assert!(svg_texts(&r.svg).contains(&"t (s) ω β σ".to_string()));
}
