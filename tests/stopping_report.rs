//! `ssm stopping-report` on the UR5: every row's stop verified and
//! replayed within the limits, S_p recomputed from its terms, the
//! monotonicity breaks the report lists are the ones the rows show, the
//! inputs' hashes are the files'.
#![allow(clippy::unwrap_used, clippy::panic)] // test code

use std::process::Command;

mod common;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

fn sha256(path: &str) -> String {
    let out = Command::new("sha256sum").arg(path).output().unwrap();
    String::from_utf8_lossy(&out.stdout)
        .split_whitespace()
        .next()
        .unwrap()
        .to_string()
}

#[test]
fn the_ur5_report_holds_its_invariants() {
    let out = std::env::temp_dir().join(format!("ssm_stopping_report_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let run = Command::new(env!("CARGO_BIN_EXE_ssm"))
        .args([
            "stopping-report",
            "--model",
            "config/robots/ur5.toml",
            "--poses",
            "64",
            "--replay-sets",
            "4",
            "--out",
            out.to_str().unwrap(),
        ])
        .current_dir(ROOT)
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&run.stdout).into_owned() + &String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{text}");
    let js: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("stopping.json")).unwrap()).unwrap();
    let rows = js["rows"].as_array().unwrap();
    // Joints 1–3, 3 speeds × 3 extensions × 3 payloads each.
    assert_eq!(rows.len(), 81, "{text}");
    let f = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap_or(f64::NAN);
    for r in rows {
        assert_eq!(r["verified"], true, "{r}");
        assert_eq!(r["replay"]["within_limits"], true, "{r}");
        // S_p from its terms.
        let s = &r["separation"];
        let (v_h, t_r, t_s, v_r) = (f(s, "v_h"), f(s, "t_r"), f(s, "t_s"), f(s, "v_r"));
        assert!((f(s, "s_h") - v_h * (t_r + t_s)).abs() < 1e-12, "{s}");
        assert!((f(s, "s_r") - v_r * t_r).abs() < 1e-12, "{s}");
        let sum = f(s, "s_h") + f(s, "s_r") + f(s, "b") + f(s, "c") + f(s, "z_d") + f(s, "z_r");
        assert!((f(s, "s_p") - sum).abs() < 1e-12, "{s}");
        assert_eq!(t_s, f(r, "stop_time_s"));
        assert_eq!(f(s, "b"), f(r, "tool_distance_m"));
        assert!((v_r - f(r, "speed_rad_s") * f(r, "lever_m")).abs() < 1e-12);
        assert!(f(r, "joint_distance_rad") > 0.0);
    }
    // Monotone: recompute the breaks from the rows, independently.
    // The report's rule: 11 %, or the search resolution (0.5 ms) if larger.
    let tol = |t: f64| 0.11 * t;
    let level = |r: &serde_json::Value| {
        [
            f(r, "speed_pct"),
            f(r, "extension_pct"),
            f(r, "payload_pct"),
        ]
    };
    let mut breaks = 0;
    for a in rows {
        for b in rows {
            let (la, lb) = (level(a), level(b));
            let diff: Vec<usize> = (0..3).filter(|&k| la[k] != lb[k]).collect();
            if a["joint"] != b["joint"] || diff.len() != 1 {
                continue;
            }
            let k = diff[0];
            if !(lb[k] > la[k] && lb[k] - la[k] < 35.0) {
                continue;
            }
            let (ta, tb) = (f(a, "stop_time_s"), f(b, "stop_time_s"));
            if tb < ta - tol(ta).max(0.0005) {
                breaks += 1;
            }
        }
    }
    let listed = js["monotone_breaks"].as_array().unwrap();
    assert_eq!(listed.len(), breaks, "{}", js["monotone_breaks"]);
    assert!(
        listed
            .iter()
            .all(|b| !b["why"].as_str().unwrap().is_empty())
    );
    // Faster is never shorter on average: the 100 % rows stop no sooner
    // than the 33 % rows of the same pose and payload.
    let mean_t = |pct: f64| {
        let v: Vec<f64> = rows
            .iter()
            .filter(|r| f(r, "speed_pct") == pct)
            .map(|r| f(r, "stop_time_s"))
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    assert!(
        mean_t(100.0) > mean_t(33.0),
        "{} {}",
        mean_t(100.0),
        mean_t(33.0)
    );
    // The speed limits: one per joint and distance, growing with the distance.
    let limits = js["speed_limits"].as_array().unwrap();
    assert_eq!(limits.len(), 12);
    for j in 1..=3 {
        let v: Vec<f64> = limits
            .iter()
            .filter(|l| l["joint"].as_u64() == Some(j))
            .map(|l| l["tool_speed_m_s"].as_f64().unwrap_or(0.0))
            .collect();
        assert!(v.windows(2).all(|w| w[1] >= w[0]), "joint {j}: {v:?}");
    }
    // The inputs are named with their hashes.
    let inputs = &js["inputs"];
    assert_eq!(
        inputs["robot_file"]["sha256"].as_str().unwrap(),
        sha256(&format!("{ROOT}/config/robots/ur5.toml"))
    );
    assert_eq!(
        inputs["urdf"]["sha256"].as_str().unwrap(),
        sha256(&format!("{ROOT}/config/robots/ur5/ur5_robot.urdf"))
    );
    assert_eq!(
        inputs["settings"]["sha256"].as_str().unwrap(),
        sha256(&format!("{ROOT}/config/service.toml"))
    );
    // The Markdown and the CSV hold every row.
    let md = std::fs::read_to_string(out.join("stopping.md")).unwrap();
    assert!(md.contains("## Joint 1") && md.contains("## Joint 3") && md.contains("S_p ≤ 2 m"));
    let csv = std::fs::read_to_string(out.join("stopping.csv")).unwrap();
    assert_eq!(csv.lines().count(), 82);
    // The one page holds everything (no outside resource) and renders in a
    // real headless browser: the screenshot is not blank.
    let html = std::fs::read_to_string(out.join("stopping.html")).unwrap();
    assert!(!html.contains("src=\"http") && !html.contains("href=\"http"));
    assert_eq!(html.matches("data:image/png;base64,").count(), 3);
    assert!(html.contains("<table>") && html.contains("Joint 3"));
    screenshot_not_blank(&out.join("stopping.html"), &out.join("shot.png"));
    let _ = std::fs::remove_dir_all(&out);
}

/// Chromium (headless, the flags this machine's network needs) draws the
/// page into a PNG that is not one colour.
fn screenshot_not_blank(page: &std::path::Path, shot: &std::path::Path) {
    let Some(chromium) = ["chromium", "chromium-browser", "google-chrome"]
        .into_iter()
        .find(|c| {
            Command::new(c)
                .arg("--version")
                .output()
                .is_ok_and(|o| o.status.success())
        })
    else {
        common::missing_tool("no headless browser (apt-get install chromium)");
        return;
    };
    let profile = shot.with_file_name("chromium-profile");
    let run = Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            "--window-size=1280,1600",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("--screenshot={}", shot.display()))
        .arg(format!("file://{}", page.display()))
        .output()
        .unwrap();
    assert!(
        shot.exists(),
        "no screenshot: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    let img = image::open(shot).unwrap().to_rgb8();
    let (w, h) = img.dimensions();
    assert!(w >= 1000 && h >= 1000, "{w}x{h}");
    let colours: std::collections::HashSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    let white = img.pixels().filter(|p| p.0 == [255, 255, 255]).count();
    assert!(colours.len() > 20, "{} colours", colours.len());
    assert!((white as f64) < 0.99 * f64::from(w * h), "blank page");
}

/// With `[brakes]` in the robot file every row gets a category-0 stop,
/// computed from that data, which follows its equations and grows with the
/// speed; a bad `[brakes]` is refused naming the field.
#[test]
fn brakes_add_a_category_0_column_computed_from_the_integrator_s_data() {
    let dir = std::env::temp_dir().join(format!("ssm_stopping_brakes_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let file = std::fs::read_to_string(format!("{ROOT}/config/robots/ur5.toml"))
        .unwrap()
        .replace(
            "urdf = \"ur5/ur5_robot.urdf\"",
            &format!("urdf = \"{ROOT}/config/robots/ur5/ur5_robot.urdf\""),
        )
        + "\n[brakes]\ndelay = 0.05\ntorque = [300.0, 300.0, 200.0, 60.0, 60.0, 60.0]\n";
    let robot = dir.join("ur5.toml");
    std::fs::write(&robot, &file).unwrap();
    let out = dir.join("report");
    let run = |robot: &std::path::Path| {
        Command::new(env!("CARGO_BIN_EXE_ssm"))
            .args(["stopping-report", "--model", robot.to_str().unwrap()])
            .args(["--joints", "1,2", "--poses", "32", "--replay-sets", "2"])
            .args(["--out", out.to_str().unwrap()])
            .current_dir(ROOT)
            .output()
            .unwrap()
    };
    let r = run(&robot);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let js: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("stopping.json")).unwrap()).unwrap();
    let rows = js["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 54);
    let f = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap();
    for row in rows {
        let c = &row["category0"];
        assert!(c["source"].as_str().unwrap().contains("[brakes]"), "{c}");
        let s = &c["stop"];
        let (v, lever) = (f(row, "speed_rad_s"), f(row, "lever_m"));
        let tau = 300.0; // joints 1 and 2 of the [brakes] above
        let m = s["inertia"].as_array().unwrap();
        let (m_lo, m_hi) = (m[0].as_f64().unwrap(), m[1].as_f64().unwrap());
        let g = f(s, "load");
        let (a_g, alpha) = (g / m_lo, (tau - g) / m_hi);
        let v1 = v + a_g * 0.05;
        let t = 0.05 + v1 / alpha;
        let angle = v * 0.05 + 0.5 * a_g * 0.05 * 0.05 + v1 * v1 / (2.0 * alpha);
        assert!((f(s, "t_s") - t).abs() < 1e-9, "{s}");
        assert!((f(s, "angle") - angle).abs() < 1e-9, "{s}");
        assert!((f(s, "tool_distance") - lever * angle).abs() < 1e-9, "{s}");
        assert!(f(s, "t_s") > 0.05);
    }
    // Faster: a longer category-0 stop at the same pose and payload.
    for a in rows {
        for b in rows {
            if a["joint"] == b["joint"]
                && a["extension_pct"] == b["extension_pct"]
                && a["payload_pct"] == b["payload_pct"]
                && f(b, "speed_pct") > f(a, "speed_pct")
            {
                assert!(f(&b["category0"]["stop"], "t_s") > f(&a["category0"]["stop"], "t_s"));
            }
        }
    }
    let md = std::fs::read_to_string(out.join("stopping.md")).unwrap();
    assert!(
        md.contains("computed from the integrator's `[brakes]` data"),
        "{md}"
    );
    // A negative delay is refused, naming the field.
    std::fs::write(&robot, file.replace("delay = 0.05", "delay = -1.0")).unwrap();
    let r = run(&robot);
    assert!(!r.status.success());
    assert!(
        String::from_utf8_lossy(&r.stderr).contains("brakes.delay[0]"),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}
