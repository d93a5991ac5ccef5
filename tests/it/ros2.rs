//! ROS 2 interop (feature `ros2`, issue 20): `blendchair ros2 bridge` and `ros2 sim` against
//! a Cyclone DDS peer (Python `cyclonedds`, another DDS implementation than RustDDS) with
//! ROS 2's topic and type names, each run inside a network namespace of its own
//! (`tests/ros2/netns.sh`: only its loopback, multicast routed on it), so nothing is sent on
//! the machine's interfaces. Three DDS tests: the bridge against `blend()` and its stale
//! stops; `ros2 sim` driven through `/cmd_vel`; and the two together in a loop, where the
//! bridge's doorway goal on `/goal_pose` is checked against the scene's truth.
//!
//! The peer's Python is `$BLENDCHAIR_ROS2_PYTHON`, by default `.venv-ros2/bin/python` (which
//! `.ci/run` creates: `python3 -m venv .venv-ros2 && .venv-ros2/bin/pip install
//! cyclonedds==11.0.1`). Without it these tests fail, never skip. Needs root for
//! `unshare -n` (CI runs as root).

use std::path::PathBuf;
use std::process::Command;

use blendchair::blend::{BlendInputs, BlendMode, BlendParams, blend};
use blendchair::chair::{ChairParams, Twist};
use blendchair::input::gamepad::StickParams;
use blendchair::ros2::joy::{JoyMap, joy_command};
use blendchair::ros2::msg::Joy;
use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn python() -> PathBuf {
    let p = std::env::var_os("BLENDCHAIR_ROS2_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join(".venv-ros2/bin/python"));
    assert!(
        p.exists(),
        "the Cyclone DDS peer's Python {} is missing: run `python3 -m venv .venv-ros2 && \
         .venv-ros2/bin/pip install cyclonedds==11.0.1` (or set BLENDCHAIR_ROS2_PYTHON)",
        p.display()
    );
    p
}

/// Runs `node` (a blendchair command line) in the background and the peer script in front,
/// both in one fresh network namespace; returns the peer's JSON and the node's stdout.
fn in_netns(node: &str, peer: &str) -> (Value, String) {
    in_netns_with(node, None, peer)
}

/// [`in_netns`] with a second blendchair node beside the first.
fn in_netns_with(node: &str, second: Option<&str>, peer: &str) -> (Value, String) {
    let dir = tempfile::tempdir().unwrap();
    let node_out = dir.path().join("node.out");
    let node_err = dir.path().join("node.err");
    let script = format!(
        "set -e\n{bin} {node} > {out} 2> {err} &\nNODE=$!\n{second}cd {peers}\n{py} {peer}\nwait\n",
        bin = env!("CARGO_BIN_EXE_blendchair"),
        second = second
            .map(|s| format!(
                "{} {s} >> {} 2>&1 &\n",
                env!("CARGO_BIN_EXE_blendchair"),
                node_err.display()
            ))
            .unwrap_or_default(),
        out = node_out.display(),
        err = node_err.display(),
        peers = root().join("tests/ros2").display(),
        py = python().display(),
    );
    let out = Command::new(root().join("tests/ros2/netns.sh"))
        .args(["bash", "-c", &script])
        .current_dir(root())
        .output()
        .expect("running tests/ros2/netns.sh (needs unshare and ip)");
    let node_stdout = std::fs::read_to_string(&node_out).unwrap_or_default();
    let node_stderr = std::fs::read_to_string(&node_err).unwrap_or_default();
    assert!(
        out.status.success(),
        "netns run failed ({}):\npeer stderr: {}\nnode stderr: {node_stderr}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let json: Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        let text = String::from_utf8_lossy(&out.stdout);
        panic!(
            "peer output is not JSON ({e}): {}",
            text.chars().take(2000).collect::<String>()
        )
    });
    assert!(
        json.get("error").is_none(),
        "peer: {json}\nnode: {node_stderr}"
    );
    (json, node_stdout)
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn bridge_matches_blend_over_cyclone_and_stops_on_stale_joy_and_sensing() {
    let (log, _) = in_netns(
        "ros2 bridge --duration 11",
        "bridge_peer.py --wall-left 1.0 --phase 0.8",
    );
    let model = blendchair::learning::load_model(root().join("assets/model.json"), None).unwrap();
    let chair = ChairParams::default();
    let stick = StickParams::for_chair(&chair);
    let cmds = log["cmd"].as_array().unwrap();
    let diags = log["diag"].as_array().unwrap();
    let events = log["events"].as_array().unwrap();
    let phase_starts: Vec<f64> = events
        .iter()
        .filter(|e| e["name"] == "phase")
        .map(|e| f(&e["t"]))
        .collect();
    let phases_end = f(&events.iter().find(|e| e["name"] == "phases_end").unwrap()["t"]);
    let phases = log["phases"].as_array().unwrap();
    assert_eq!(phases.len(), phase_starts.len());

    // 1. Each phase's steady commands (from 0.2 s after the peer switched its inputs, when
    //    v_x, the previous command's v, has settled) are blend() on the peer's inputs.
    let mut max_err = 0.0f64;
    let mut checked = 0;
    let mut mixed = 0;
    for (k, p) in phases.iter().enumerate() {
        let from = phase_starts[k] + 0.2;
        let to = phase_starts.get(k + 1).copied().unwrap_or(phases_end);
        let joy = Joy {
            axes: vec![f(&p["stick"][0]) as f32, f(&p["stick"][1]) as f32],
            buttons: vec![0],
            ..Joy::default()
        };
        let (uv, uw) = joy_command(&joy, &JoyMap::default(), &stick);
        let plan = Twist::new(f(&p["nav"][0]) as f32, f(&p["nav"][1]) as f32);
        // The bridge's features of the peer's scan (a wall 1 m to the left), checked against
        // the geometry: d_l = 1 − W/2, nothing ahead or to the right (the 3 m cap).
        let d = diags
            .iter()
            .map(|d| &d["d"])
            .find(|d| d["mode"] == "blend")
            .expect("no blend period");
        let (dl, df, dr) = (
            f(&d["d_l"]) as f32,
            f(&d["d_f"]) as f32,
            f(&d["d_r"]) as f32,
        );
        assert!((dl - (1.0 - chair.width / 2.0)).abs() < 1e-4, "d_l {dl}");
        assert_eq!((df, dr), (3.0, 3.0));
        let speed = 0.5 * (plan.v + uv);
        let [sl, sr] = model.sigma([dl, df, dr, speed]);
        let want = blend(
            BlendMode::Variance,
            &BlendInputs {
                user: Twist::new(uv, uw),
                planner: plan,
                sigma_l: sl,
                sigma_r: sr,
                nearest_obstacle: dl.min(df).min(dr),
                speed,
                max_speed: chair.max_forward_speed,
            },
            &BlendParams::default(),
        );
        let window: Vec<&Value> = cmds
            .iter()
            .filter(|c| f(&c["t"]) >= from && f(&c["t"]) < to)
            .collect();
        assert!(
            window.len() >= 8,
            "phase {k}: only {} commands",
            window.len()
        );
        for c in &window {
            let err = (f(&c["v"]) - want.command.v as f64)
                .abs()
                .max((f(&c["omega"]) - want.command.omega as f64).abs());
            assert!(
                err <= 1e-6,
                "phase {k}: /cmd_vel ({}, {}) vs blend() {:?}",
                c["v"],
                c["omega"],
                want.command
            );
            max_err = max_err.max(err);
            checked += 1;
        }
        // The diagnostics of the same window: mode, β and Δω as blend() has them.
        for d in diags
            .iter()
            .filter(|d| f(&d["t"]) >= from && f(&d["t"]) < to)
            .map(|d| &d["d"])
        {
            assert_eq!(d["mode"], "blend");
            assert!((f(&d["beta"]) - want.beta as f64).abs() <= 1e-6);
            assert!((f(&d["delta_omega"]) - want.delta_omega as f64).abs() <= 1e-6);
            assert!((f(&d["sigma_l"]) - sl as f64).abs() <= 1e-6);
        }
        if want.beta > 0.01 && want.beta < 0.99 {
            mixed += 1;
        }
    }
    assert!(mixed >= 2, "the phases must mix user and plan (0 < β < 1)");
    eprintln!("bridge vs blend(): {checked} commands, max |error| {max_err:.2e}");

    // 2. /joy silent: zero within one control period (0.05 s) of going stale (0.5 s), with
    //    0.1 s for delivery, the peer's polling and scheduling on a busy 2-core CI machine
    //    (measured here: 0.503–0.547 s; the bridge's own law is checked exactly in its unit
    //    tests). A timeout of a second, or no stop, still fails.
    let silent = f(&log["joy_silent_from"]);
    let first_stop = diags
        .iter()
        .find(|d| f(&d["t"]) > silent && d["d"]["mode"] == "stop-joy")
        .expect("no stop after /joy went silent");
    let latency = f(&first_stop["t"]) - silent;
    eprintln!("stale /joy → stop after {latency:.3} s (timeout 0.5 s, period 0.05 s)");
    assert!(
        (0.45..=0.5 + 0.05 + 0.1).contains(&latency),
        "stop {latency:.3} s after the last /joy"
    );
    let stopped_cmd = cmds
        .iter()
        .find(|c| f(&c["t"]) >= f(&first_stop["t"]))
        .unwrap();
    assert_eq!((f(&stopped_cmd["v"]), f(&stopped_cmd["omega"])), (0.0, 0.0));
    // Moving until then (the stop is the timeout's, not something else's).
    assert!(
        cmds.iter()
            .filter(|c| f(&c["t"]) > silent && f(&c["t"]) < silent + 0.4)
            .all(|c| f(&c["v"]) > 0.1)
    );

    // 3. Sensing silent: the same.
    let silent = f(&log["scan_silent_from"]);
    let first_stop = diags
        .iter()
        .find(|d| f(&d["t"]) > silent && d["d"]["mode"] == "stop-sensing")
        .expect("no stop after /scan went silent");
    let latency = f(&first_stop["t"]) - silent;
    eprintln!("lost sensing → stop after {latency:.3} s");
    assert!((0.45..=0.5 + 0.05 + 0.1).contains(&latency), "{latency}");
    let last = cmds.last().unwrap();
    assert_eq!((f(&last["v"]), f(&last["omega"])), (0.0, 0.0));
}

#[test]
fn sim_is_driven_through_cmd_vel_and_publishes_odom_clock_points_and_ranges() {
    let (log, node_stdout) = in_netns(
        "ros2 sim --scene scenes/hallway.ron --seconds 8",
        "sim_peer.py --v 0.4 --omega 0.3 --drive 3 --after 1.5",
    );
    let odom = log["odom"].as_array().unwrap();
    let drive_start = f(&log["drive_start"]);
    let drive_end = f(&log["drive_end"]);
    let yaw = |o: &Value| 2.0 * f(&o["qz"]).atan2(f(&o["qw"]));
    // Steady driving (1 s after the first command: the drive's acceleration limits): the
    // commanded speeds, and a pose that integrates them.
    let steady: Vec<&Value> = odom
        .iter()
        .filter(|o| f(&o["wall"]) > drive_start + 1.0 && f(&o["wall"]) < drive_end)
        .collect();
    assert!(steady.len() >= 50, "{} odometry samples", steady.len());
    for o in &steady {
        assert_eq!(
            (o["frame"].as_str(), o["child"].as_str()),
            (Some("odom"), Some("base_link"))
        );
        assert!((f(&o["v"]) - 0.4).abs() < 0.01, "v {}", o["v"]);
        assert!((f(&o["omega"]) - 0.3).abs() < 0.01, "ω {}", o["omega"]);
    }
    let (a, b) = (steady[0], steady[steady.len() - 1]);
    let dt = f(&b["stamp"]) - f(&a["stamp"]);
    let mut dyaw = yaw(b) - yaw(a);
    dyaw = dyaw.sin().atan2(dyaw.cos());
    assert!(
        (dyaw - 0.3 * dt).abs() < 0.02 * 0.3 * dt + 0.01,
        "Δθ {dyaw} over {dt} s"
    );
    // An arc of radius v/ω: chord length 2 (v/ω) sin(Δθ/2).
    let chord = (f(&b["x"]) - f(&a["x"])).hypot(f(&b["y"]) - f(&a["y"]));
    let want = 2.0 * (0.4 / 0.3) * (0.5 * 0.3 * dt).sin();
    assert!(
        (chord - want).abs() < 0.02 * want + 0.01,
        "chord {chord} vs {want}"
    );
    // /cmd_vel silent: the chair stops (0.5 s timeout and the drive's deceleration).
    let last = odom.last().unwrap();
    assert!(f(&last["wall"]) > drive_end + 1.2);
    assert_eq!((f(&last["v"]), f(&last["omega"])), (0.0, 0.0));
    // /clock in 10 ms steps, increasing.
    let clock: Vec<f64> = log["clock"].as_array().unwrap().iter().map(f).collect();
    assert!(clock.len() > 300);
    assert!(
        clock
            .windows(2)
            .all(|w| ((w[1] - w[0]) - 0.01).abs() < 1e-6)
    );
    // The depth cloud in the chair's frame, the six IR ranges, tf.
    let clouds = log["clouds"].as_array().unwrap();
    assert!(clouds.len() >= 10);
    for c in clouds {
        assert_eq!(c["frame"], "base_link");
        assert!(f(&c["width"]) > 100.0);
        assert_eq!(f(&c["bytes"]), f(&c["width"]) * 16.0);
    }
    let ranges = log["ranges"].as_array().unwrap();
    assert_eq!(ranges.len(), 6);
    let config = blendchair::sim::SimConfig::default();
    for r in ranges {
        let r = r.as_array().unwrap();
        assert!(r.len() > 50, "{} ranges", r.len());
        for x in r {
            match x {
                Value::String(s) => assert!(["inf", "-inf", "nan"].contains(&s.as_str()), "{s}"),
                x => assert!(
                    (config.ir.min_range as f64..=config.ir.max_range as f64 + 0.2).contains(&f(x))
                ),
            }
        }
    }
    // The hallway's walls are in reach of some sensor on the way.
    assert!(
        ranges
            .iter()
            .any(|r| r.as_array().unwrap().iter().any(Value::is_f64))
    );
    assert!(f(&log["tf"]) > 50.0);
    assert!(node_stdout.contains("8.00 s simulated"), "{node_stdout}");
    // The organised depth frames at 2 Hz (read by the bridge in the loop test below).
    assert!(node_stdout.contains(" 16 depth frames"), "{node_stdout}");
}

#[test]
fn bad_topic_names_and_flags_exit_2() {
    // In a namespace too: were a check missing, the node would start and must not reach the
    // machine's interfaces (the `--duration` ends it).
    for args in [
        &["bridge", "--duration", "1", "--joy-topic", "/bad//name"][..],
        &["bridge", "--duration", "1", "--rate", "0"],
        &[
            "bridge",
            "--duration",
            "1",
            "--points-topic",
            "none",
            "--scan-topic",
            "none",
        ],
        &["bridge", "--duration", "1", "--blend", "nope"],
        &["bridge", "--duration", "1", "--depth-topic", "bad topic"],
        &["bridge", "--duration", "1", "--goal-topic", "/goal//pose"],
        &["sim", "--seconds", "1", "--scene", "scenes/missing.ron"],
        &[
            "sim",
            "--seconds",
            "1",
            "--scene",
            "scenes/hallway.ron",
            "--rate",
            "-1",
        ],
        &[
            "sim",
            "--seconds",
            "1",
            "--scene",
            "scenes/hallway.ron",
            "--depth-hz",
            "0",
        ],
    ] {
        let out = Command::new(root().join("tests/ros2/netns.sh"))
            .args([env!("CARGO_BIN_EXE_blendchair"), "ros2"])
            .args(args)
            .current_dir(root())
            .output()
            .unwrap();
        assert_eq!(
            out.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn sim_and_bridge_close_the_loop_through_points_odom_and_cmd_vel() {
    // The README's simulation recipe: `ros2 sim` publishes /points, /camera/depth/points and
    // /odom, the bridge blends on them and its /cmd_vel drives the sim, and it detects the
    // doorway on the depth frames and publishes its goal on /goal_pose; the Cyclone peer is
    // the user and the autonomy, and reads the goal.
    let (log, node_stdout) = in_netns_with(
        "ros2 sim --scene scenes/hallway.ron --seconds 9",
        Some("ros2 bridge --scan-topic none --duration 8"),
        "chain_peer.py",
    );
    let modes = &log["modes"];
    assert!(f(&modes["blend"]) >= 40.0, "{modes}");
    let last = &log["last"];
    assert_eq!(last["mode"], "blend");
    // Features from the sim's depth cloud: the hallway's far wall ahead, under the 3 m cap.
    assert!(f(&last["d_f"]) < 3.0, "{last}");
    // v_x from the sim's /odom (not the command): what the chair drives.
    assert!(
        (f(&last["speed"]) - f(&log["odom_v"])).abs() < 0.05,
        "{log}"
    );
    assert!(node_stdout.contains("9.00 s simulated"), "{node_stdout}");

    // The doorway goal: only after the button, in the odometry frame (the sim's is the
    // scene's), 1 m past the hallway's door along its normal. Measured here: 10 goals a run,
    // the farthest 13–28 mm and 0.03–0.32° from the truth over seven runs (three beside one
    // or two busy loops), the chair driving toward the door at up to 0.47 m/s; the first
    // 0.04–0.07 s after the press.
    let scene = blendchair::scene::Scene::load(root().join("scenes/hallway.ron")).unwrap();
    let truth = scene.truth.unwrap();
    let distance = blendchair::config::Config::default()
        .assist
        .tracker
        .goal
        .goal_distance_m;
    let want = truth.center + truth.normal * distance;
    let want_yaw = truth.normal.to_angle() as f64;
    let press = f(&log["press"]);
    let goals = log["goals"].as_array().unwrap();
    // 2 Hz from the press (1 s) to the peer's end (6 s): 10; a missed frame or two allowed.
    assert!(goals.len() >= 7, "{} goals: {log}", goals.len());
    let (mut max_err, mut max_yaw) = (0.0f64, 0.0f64);
    for g in goals {
        assert_eq!(g["frame"], "odom", "{g}");
        assert!(f(&g["t"]) > press, "a goal before the button: {g}");
        let err = (f(&g["x"]) - want.x as f64).hypot(f(&g["y"]) - want.y as f64);
        let dyaw = f(&g["yaw"]) - want_yaw;
        let yaw_err = dyaw.sin().atan2(dyaw.cos()).abs();
        assert!(
            err < 0.05 && yaw_err < 2f64.to_radians() && f(&g["z"]) == 0.0,
            "goal {g} vs truth {want} ({want_yaw} rad)"
        );
        max_err = max_err.max(err);
        max_yaw = max_yaw.max(yaw_err);
    }
    let first = f(&goals[0]["t"]) - press;
    eprintln!(
        "/goal_pose: {} goals, max {:.1} mm and {:.2}° from the truth; the first {first:.2} s after the press",
        goals.len(),
        max_err * 1e3,
        max_yaw.to_degrees()
    );
    assert!(first < 1.0, "first goal {first:.2} s after the press");
    // The diagnostics said so: off before the button, tracking after.
    let states = &log["doorway"];
    assert!(
        f(&states["off"]) >= 1.0 && f(&states["tracking"]) >= 5.0,
        "{states}"
    );
    assert_eq!(last["doorway"]["frame"], "odom");
}
