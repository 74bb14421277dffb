//! The flight recorder and its replay over real processes and real shared
//! memory: a demo-like run recorded (every sample, the settings), replayed
//! bit for bit; a changed setting found; a recorder killed with `kill -9`
//! leaves a readable file. Timing numbers are printed, not asserted.
#![allow(clippy::unwrap_used, clippy::panic)] // test code

mod common;

use common::{Proc, missing_tool, read_json, recorder, scratch, shipped_config, unique_prefix};
use mcap::read::Options;
use ssm_runtime::recording::{self, meta};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

/// One scenario at a time (real-time processes, two cores).
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

/// Start the recorder and wait until it writes its file (subscribed).
fn start_recorder(dir: &Path, prefix: &str, out: &Path, extra: &[&str]) -> Proc {
    recorder(dir, "record", prefix, out, out, extra)
}

/// `ssm replay FILE extra…`: its stdout, and the number after `key: `.
fn replay(file: &Path, extra: &[&str]) -> (String, BTreeMap<String, String>) {
    let out = Command::new(env!("CARGO_BIN_EXE_ssm"))
        .arg("replay")
        .arg(file)
        .args(extra)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "replay failed:\n{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines = text
        .lines()
        .filter_map(|l| l.split_once(": "))
        .map(|(k, v)| (k.to_owned(), v.to_owned()))
        .collect();
    (text, lines)
}

fn num(lines: &BTreeMap<String, String>, key: &str) -> u64 {
    lines[key].parse().unwrap()
}

/// Messages per topic and the metadata of a whole (finished) file.
fn read_back(file: &Path) -> (BTreeMap<String, Vec<mcap::Message<'static>>>, mcap::Summary) {
    let buf = std::fs::read(file).unwrap();
    let summary = mcap::Summary::read(&buf)
        .unwrap()
        .expect("a summary section");
    let mut by_topic: BTreeMap<String, Vec<_>> = BTreeMap::new();
    for m in mcap::MessageStream::new(&buf).unwrap() {
        let m = m.unwrap();
        by_topic.entry(m.channel.topic.clone()).or_default().push(m);
    }
    (by_topic, summary)
}

fn seqs<T: recording::Wire>(msgs: &[mcap::Message<'static>]) -> Vec<u64> {
    msgs.iter()
        .map(|m| recording::from_bytes::<T>(&m.data).expect("size").seq())
        .collect()
}

/// No gap and no session restart: every sample from the first to the last.
fn without_gaps(name: &str, s: &[u64]) {
    for w in s.windows(2) {
        assert_eq!(w[1], w[0] + 1, "{name}: sequence {} -> {}", w[0], w[1]);
    }
}

#[test]
fn a_recorded_run_holds_every_sample_and_replays_bit_for_bit() {
    let _one = serial();
    let prefix = unique_prefix("rec");
    let dir = scratch(&prefix);
    let d = dir.to_str().unwrap();
    let file = dir.join("run.mcap");
    let mut rec = start_recorder(&dir, &prefix, &file, &[]);
    let mut serve = Proc::start(
        &dir,
        "serve",
        &[
            "serve",
            "--prefix",
            &prefix,
            "--config",
            shipped_config(),
            "--report",
            d,
        ],
        &[],
    );
    let mut tracker = Proc::start(
        &dir,
        "tracker",
        &["mock-tracker", "--prefix", &prefix, "--seconds", "30"],
        &[],
    );
    let mut ctl = Proc::start(
        &dir,
        "controller",
        &[
            "mock-controller",
            "--prefix",
            &prefix,
            "--config",
            shipped_config(),
            "--report",
            d,
            "--seconds",
            "5",
            "--repeat",
        ],
        &[],
    );
    let status = ctl
        .wait_exit(Duration::from_secs(60))
        .expect("controller ends");
    assert!(status.success(), "{}", ctl.log());
    assert!(tracker.terminate().success());
    assert!(serve.terminate().success());
    assert!(rec.terminate().success(), "{}", rec.log());
    let ctl_report = read_json(&dir.join("controller.json"));
    let svc = read_json(&dir.join("service.json"));
    let summary = read_json(&dir.join("record.json"));
    eprintln!(
        "recorder: {}",
        rec.log()
            .lines()
            .filter(|l| l.contains("ssm record:"))
            .collect::<Vec<_>>()
            .join("\n")
    );

    let (by_topic, mcap_summary) = read_back(&file);
    // Schemas and channels.
    let mut types: Vec<(String, String, String)> = mcap_summary
        .channels
        .values()
        .map(|c| {
            let s = c.schema.as_ref().expect("a schema");
            (c.topic.clone(), s.name.clone(), s.encoding.clone())
        })
        .collect();
    types.sort();
    assert_eq!(
        types,
        [
            ("/ssm/command", "ssm::SafetyCommand::v3"),
            ("/ssm/human", "ssm::HumanState::v3"),
            ("/ssm/path", "ssm::PathMessage::v3"),
            ("/ssm/robot_state", "ssm::RobotState::v3"),
        ]
        .map(|(t, n)| (
            t.to_owned(),
            n.to_owned(),
            recording::SCHEMA_ENCODING.to_owned()
        ))
    );
    assert!(mcap_summary.chunk_indexes.len() > 1, "chunked");
    assert!(
        mcap_summary
            .chunk_indexes
            .iter()
            .all(|c| c.compression == "zstd")
    );
    // Every sample the peers published: the controller's states, the
    // service's commands, without a gap.
    let robot = seqs::<ssm_shm_types::RobotState>(&by_topic["/ssm/robot_state"]);
    let commands = seqs::<ssm_shm_types::SafetyCommand>(&by_topic["/ssm/command"]);
    let humans = seqs::<ssm_shm_types::HumanState>(&by_topic["/ssm/human"]);
    without_gaps("robot", &robot);
    without_gaps("command", &commands);
    without_gaps("human", &humans);
    assert_eq!(
        robot.len() as u64,
        ctl_report["states_published"].as_u64().unwrap()
    );
    assert_eq!(robot[0], 1);
    assert_eq!(commands.len() as u64, svc["checks"].as_u64().unwrap());
    assert_eq!(commands[0], 1);
    assert!(!by_topic["/ssm/path"].is_empty());
    for t in ["/ssm/robot_state", "/ssm/command", "/ssm/human"] {
        assert_eq!(summary["channels"][t]["gaps"], 0, "{summary}");
    }
    eprintln!(
        "recorded {} states, {} paths, {} humans, {} commands; recorder CPU {:.2} s over {:.1} s",
        robot.len(),
        by_topic["/ssm/path"].len(),
        humans.len(),
        commands.len(),
        summary["cpu_s"].as_f64().unwrap(),
        summary["seconds"].as_f64().unwrap()
    );

    // Metadata: the settings' text, its SHA-256, the model, the version.
    let buf = std::fs::read(&file).unwrap();
    let mut metadata = BTreeMap::new();
    for idx in &mcap_summary.metadata_indexes {
        let m = mcap::read::metadata(&buf, idx).unwrap();
        metadata.insert(m.name.clone(), m.metadata);
    }
    let cfg_text = std::fs::read_to_string(shipped_config()).unwrap();
    assert_eq!(metadata[meta::CONFIG][meta::TEXT], cfg_text);
    assert_eq!(
        metadata[meta::CONFIG][meta::SHA256],
        recording::sha256_hex(cfg_text.as_bytes())
    );
    let model_path = PathBuf::from(&metadata[meta::MODEL][meta::PATH]);
    let model_text = std::fs::read_to_string(&model_path).unwrap();
    assert_eq!(metadata[meta::MODEL][meta::TEXT], model_text);
    assert_eq!(
        metadata[meta::MODEL][meta::SHA256],
        recording::sha256_hex(model_text.as_bytes())
    );
    assert_eq!(
        metadata[meta::RECORDING][meta::VERSION],
        env!("CARGO_PKG_VERSION")
    );
    assert_eq!(metadata[meta::RECORDING]["prefix"], prefix);
    assert_eq!(
        metadata[meta::CHANNELS]["/ssm/robot_state.buffer"],
        ssm_shm_types::services::RECORDER_BUFFER_SIZE.to_string()
    );
    assert_eq!(
        metadata[meta::SUMMARY]["/ssm/command.messages"],
        commands.len().to_string()
    );

    // Replay with the recorded settings: every command bit for bit.
    let (text, lines) = replay(&file, &[]);
    eprintln!("{text}");
    assert_eq!(num(&lines, "mismatches"), 0, "{text}");
    assert_eq!(num(&lines, "compared"), commands.len() as u64, "{text}");
    assert_eq!(num(&lines, "unsynced"), 0, "{text}");

    // A changed setting (the human's speed) changes the zones: found.
    let changed = dir.join("faster_human.toml");
    let faster = cfg_text.replacen("human_speed = 1.6", "human_speed = 2.0", 1);
    assert_ne!(
        faster, cfg_text,
        "the shipped settings name human_speed = 1.6"
    );
    std::fs::write(&changed, faster).unwrap();
    let (text, lines) = replay(&file, &["--config", changed.to_str().unwrap()]);
    assert!(num(&lines, "mismatches") > 0, "{text}");
    eprintln!("with human_speed = 2.0: mismatches {}", lines["mismatches"]);
}

#[test]
fn a_recorder_killed_with_sigkill_leaves_a_file_readable_up_to_the_last_second() {
    let _one = serial();
    let prefix = unique_prefix("rec9");
    let dir = scratch(&prefix);
    let file = dir.join("killed.mcap");
    let mut rec = start_recorder(&dir, &prefix, &file, &[]);
    let _serve = Proc::start(
        &dir,
        "serve",
        &["serve", "--prefix", &prefix, "--config", shipped_config()],
        &[],
    );
    let _tracker = Proc::start(
        &dir,
        "tracker",
        &["mock-tracker", "--prefix", &prefix, "--seconds", "30"],
        &[],
    );
    std::thread::sleep(Duration::from_secs(3));
    let killed_ns = ssm_runtime::monotonic_ns().unwrap();
    rec.kill9();

    let buf = std::fs::read(&file).unwrap();
    // A finished file would have a summary; this one was cut short.
    let mut last_log = 0u64;
    let mut n = 0u64;
    let mut humans = 0u64;
    for m in mcap::MessageStream::new_with_options(&buf, Options::IgnoreEndMagic.into()).unwrap() {
        let Ok(m) = m else { break };
        n += 1;
        humans += u64::from(m.channel.topic == "/ssm/human");
        last_log = last_log.max(m.log_time);
    }
    let lost_s = (killed_ns.saturating_sub(last_log)) as f64 * 1e-9;
    eprintln!(
        "kill -9: {} bytes, {n} messages ({humans} human samples) readable; the last received {lost_s:.3} s before the kill",
        buf.len()
    );
    assert!(humans > 1000, "{n} messages");
    assert!(
        last_log > 0 && lost_s < 1.0,
        "last message {lost_s} s before the kill"
    );
    // The replay reads it as well (the settings are in its first records).
    let (text, lines) = replay(&file, &[]);
    assert!(text.contains("cut short"), "{text}");
    assert_eq!(num(&lines, "mismatches"), 0, "{text}");
}

#[test]
fn rotation_writes_numbered_files_that_replay_as_one_recording() {
    let _one = serial();
    let prefix = unique_prefix("rot");
    let dir = scratch(&prefix);
    let out = dir.join("rot.mcap");
    let first = recording::segment_path(&out, true, 1);
    let mut rec = recorder(&dir, "record", &prefix, &out, &first, &["--rotate-s", "1"]);
    let mut serve = Proc::start(
        &dir,
        "serve",
        &["serve", "--prefix", &prefix, "--config", shipped_config()],
        &[],
    );
    let mut tracker = Proc::start(
        &dir,
        "tracker",
        &["mock-tracker", "--prefix", &prefix, "--seconds", "30"],
        &[],
    );
    std::thread::sleep(Duration::from_millis(3500));
    assert!(tracker.terminate().success());
    assert!(serve.terminate().success());
    assert!(rec.terminate().success(), "{}", rec.log());
    let files: Vec<PathBuf> = (1..)
        .map(|i| recording::segment_path(&out, true, i))
        .take_while(|p| p.exists())
        .collect();
    assert!(files.len() >= 3, "{files:?}");
    let mut commands = Vec::new();
    for f in &files {
        let (by_topic, _) = read_back(f);
        commands.extend(seqs::<ssm_shm_types::SafetyCommand>(
            by_topic.get("/ssm/command").map_or(&[][..], Vec::as_slice),
        ));
    }
    without_gaps("command across files", &commands);
    let out = Command::new(env!("CARGO_BIN_EXE_ssm"))
        .arg("replay")
        .args(&files)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.lines().any(|l| l == "mismatches: 0"), "{text}");
    assert!(
        text.lines()
            .any(|l| l == format!("compared: {}", commands.len())),
        "{text}"
    );
}

#[test]
fn the_service_and_a_peer_restarting_under_the_recorder_do_not_end_the_recording() {
    let _one = serial();
    let prefix = unique_prefix("rerun");
    let dir = scratch(&prefix);
    let file = dir.join("restarts.mcap");
    let mut rec = start_recorder(&dir, &prefix, &file, &[]);
    let serve_args = ["serve", "--prefix", &prefix, "--config", shipped_config()];
    let tracker_args = ["mock-tracker", "--prefix", &prefix, "--seconds", "30"];
    let mut serve = Proc::start(&dir, "serve1", &serve_args, &[]);
    let mut tracker = Proc::start(&dir, "tracker1", &tracker_args, &[]);
    std::thread::sleep(Duration::from_millis(1500));
    // The service restarts, then the tracker (each counts seq from 1 again).
    assert!(serve.terminate().success(), "{}", serve.log());
    std::thread::sleep(Duration::from_millis(300));
    let mut serve = Proc::start(&dir, "serve2", &serve_args, &[]);
    std::thread::sleep(Duration::from_millis(1500));
    assert!(tracker.terminate().success());
    let mut tracker = Proc::start(&dir, "tracker2", &tracker_args, &[]);
    std::thread::sleep(Duration::from_millis(1500));
    assert!(rec.alive(), "the recorder ended:\n{}", rec.log());
    assert!(tracker.terminate().success());
    assert!(serve.terminate().success(), "{}", serve.log());
    assert!(rec.terminate().success(), "{}", rec.log());

    let (by_topic, _) = read_back(&file);
    let restarts = |s: &[u64]| s.windows(2).filter(|w| w[1] < w[0]).count();
    let commands = seqs::<ssm_shm_types::SafetyCommand>(&by_topic["/ssm/command"]);
    let humans = seqs::<ssm_shm_types::HumanState>(&by_topic["/ssm/human"]);
    eprintln!(
        "restarts: {} commands, {} human samples recorded",
        commands.len(),
        humans.len()
    );
    // Both service sessions and both tracker sessions are in the one file,
    // each without a gap.
    assert_eq!(restarts(&commands), 1, "service sessions: {commands:?}");
    assert_eq!(restarts(&humans), 1, "tracker sessions");
    for s in [&commands, &humans] {
        let cut = s.windows(2).position(|w| w[1] < w[0]).unwrap() + 1;
        assert!(
            cut > 100 && s.len() - cut > 100,
            "{} and {}",
            cut,
            s.len() - cut
        );
        without_gaps("first session", &s[..cut]);
        without_gaps("second session", &s[cut..]);
    }
    // The replay starts the check afresh at the service's restart.
    let (text, lines) = replay(&file, &[]);
    assert_eq!(num(&lines, "sessions"), 2, "{text}");
    assert_eq!(num(&lines, "mismatches"), 0, "{text}");
    assert_eq!(num(&lines, "compared"), commands.len() as u64, "{text}");
}

/// A small file system of its own (tmpfs), unmounted on drop.
struct TinyFs(PathBuf);

impl Drop for TinyFs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_full_disk_is_a_logged_error_of_the_recorder_and_never_touches_the_service() {
    let _one = serial();
    let prefix = unique_prefix("full");
    let dir = scratch(&prefix);
    let mnt = dir.join("tiny");
    std::fs::create_dir_all(&mnt).unwrap();
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=256k", "tmpfs"])
        .arg(&mnt)
        .output();
    if !mounted.as_ref().is_ok_and(|o| o.status.success()) {
        missing_tool(&format!(
            "cannot mount a tmpfs here (needs root): {mounted:?}"
        ));
        return;
    }
    let _fs = TinyFs(mnt.clone());
    let file = mnt.join("full.mcap");
    let mut rec = start_recorder(&dir, &prefix, &file, &[]);
    let report = dir.join("serve");
    let mut serve = Proc::start(
        &dir,
        "serve",
        &[
            "serve",
            "--prefix",
            &prefix,
            "--config",
            shipped_config(),
            "--report",
            report.to_str().unwrap(),
        ],
        &[],
    );
    let mut tracker = Proc::start(
        &dir,
        "tracker",
        &["mock-tracker", "--prefix", &prefix, "--seconds", "30"],
        &[],
    );
    // 256 kB hold about a second of the service and the tracker.
    std::thread::sleep(Duration::from_secs(4));
    assert!(
        rec.alive(),
        "the recorder ended on a full disk:\n{}",
        rec.log()
    );
    assert!(tracker.terminate().success());
    assert!(serve.terminate().success(), "{}", serve.log());
    assert!(rec.terminate().success(), "{}", rec.log());
    let log = rec.log();
    assert!(log.contains("cannot write the recording"), "{log}");
    let summary = read_json(&dir.join("record.json"));
    let errors = summary["write_errors"].as_u64().unwrap();
    let lost = summary["not_written"].as_u64().unwrap();
    eprintln!("full disk: {errors} write errors, {lost} samples not written");
    assert!(errors >= 1 && lost > 1000, "{summary}");
    // The service ran on as if nothing happened: a check every period.
    let service = read_json(&report.join("service.json"));
    let checks = service["checks"].as_u64().unwrap();
    assert!(checks > 600, "{checks} checks in ~4 s at 200 Hz");
    // What reached the disk before it filled is readable.
    let buf = std::fs::read(&file).unwrap();
    let readable = mcap::MessageStream::new_with_options(&buf, Options::IgnoreEndMagic.into())
        .unwrap()
        .take_while(Result::is_ok)
        .count();
    assert!(readable > 100, "{readable} messages readable");
}

#[test]
fn a_recording_of_the_demo_replays_with_no_mismatch_and_opens_in_foxglove() {
    let _one = serial();
    let prefix = unique_prefix("demorec");
    let dir = scratch(&prefix);
    let file = dir.join("demo.mcap");
    let out = Command::new(env!("CARGO_BIN_EXE_ssm"))
        .args([
            "demo",
            "--seconds",
            "6",
            "--config",
            shipped_config(),
            "--record",
        ])
        .arg(&file)
        .arg("--report")
        .arg(dir.join("report"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let (by_topic, _) = read_back(&file);
    let commands = by_topic["/ssm/command"].len();
    assert!(commands > 600, "{commands} commands in 6 s at 200 Hz");
    for view in ["/ssm/view/scene", "/ssm/view/tf", "/ssm/view/check"] {
        assert_eq!(by_topic.get(view).map_or(0, Vec::len), commands, "{view}");
    }
    let (text, lines) = replay(&file, &[]);
    assert_eq!(num(&lines, "compared"), commands as u64, "{text}");
    assert_eq!(num(&lines, "mismatches"), 0, "{text}");
}

/// One short recorded run (record + serve + tracker + controller for 5 s),
/// made once and shared by the what-if tests.
fn shared_recording() -> &'static Path {
    static REC: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    REC.get_or_init(|| {
        let _one = serial();
        let prefix = unique_prefix("whatif");
        let dir = scratch(&prefix);
        let file = dir.join("whatif.mcap");
        let mut rec = start_recorder(&dir, &prefix, &file, &[]);
        let mut serve = Proc::start(
            &dir,
            "serve",
            &["serve", "--prefix", &prefix, "--config", shipped_config()],
            &[],
        );
        let mut tracker = Proc::start(
            &dir,
            "tracker",
            &["mock-tracker", "--prefix", &prefix, "--seconds", "30"],
            &[],
        );
        let mut ctl = Proc::start(
            &dir,
            "controller",
            &[
                "mock-controller",
                "--prefix",
                &prefix,
                "--config",
                shipped_config(),
                "--seconds",
                "5",
                "--repeat",
                "--report",
                dir.to_str().unwrap(),
            ],
            &[],
        );
        let status = ctl
            .wait_exit(Duration::from_secs(60))
            .expect("controller ends");
        assert!(status.success(), "{}", ctl.log());
        assert!(tracker.terminate().success());
        assert!(serve.terminate().success());
        assert!(rec.terminate().success(), "{}", rec.log());
        file
    })
}

/// The shipped settings with `human_speed = 2.0`, written next to `file`.
fn faster_human_config(file: &Path) -> PathBuf {
    let text = std::fs::read_to_string(shipped_config()).unwrap();
    let faster = text.replacen("human_speed = 1.6", "human_speed = 2.0", 1);
    assert_ne!(faster, text, "the shipped settings name human_speed = 1.6");
    let p = file.with_file_name("faster_human.toml");
    std::fs::write(&p, faster).unwrap();
    p
}

/// A PNG that decodes, of a sensible size and not of one colour: the
/// number of distinct colours.
fn decoded_png(path: &Path) -> usize {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8();
    let (w, h) = img.dimensions();
    assert!(w >= 800 && h >= 600, "{}: {w}x{h}", path.display());
    let colours: std::collections::HashSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    assert!(
        colours.len() > 20,
        "{}: {} colours",
        path.display(),
        colours.len()
    );
    // Mostly white background, but far from all of it.
    let white = img.pixels().filter(|p| p.0 == [255, 255, 255]).count();
    let frac = white as f64 / f64::from(w * h);
    assert!(
        frac < 0.97,
        "{}: {:.1} % white",
        path.display(),
        frac * 100.0
    );
    colours.len()
}

fn u(v: &serde_json::Value, path: &[&str]) -> u64 {
    let mut x = v;
    for k in path {
        x = &x[*k];
    }
    x.as_u64()
        .unwrap_or_else(|| panic!("{}: {x}", path.join(".")))
}

fn f(v: &serde_json::Value, path: &[&str]) -> f64 {
    let mut x = v;
    for k in path {
        x = &x[*k];
    }
    x.as_f64()
        .unwrap_or_else(|| panic!("{}: {x}", path.join(".")))
}

#[test]
fn a_what_if_with_the_recorded_settings_adds_and_removes_no_stop() {
    let file = shared_recording();
    let out = file.with_file_name("same");
    let (text, lines) = replay(file, &["--report", out.to_str().unwrap()]);
    assert_eq!(num(&lines, "differences from the recording"), 0, "{text}");
    assert_eq!(num(&lines, "continue to stop"), 0, "{text}");
    assert_eq!(num(&lines, "stop to continue"), 0, "{text}");
    let js = read_json(&out.join("whatif.json"));
    assert_eq!(u(&js, &["stops", "continue_to_stop"]), 0, "{js}");
    assert_eq!(u(&js, &["stops", "stop_to_continue"]), 0);
    assert_eq!(u(&js, &["episodes", "added"]), 0);
    assert_eq!(u(&js, &["episodes", "removed"]), 0);
    assert_eq!(u(&js, &["replay", "action_differs"]), 0);
    assert_eq!(
        u(&js, &["stops", "recorded"]),
        u(&js, &["stops", "what_if"])
    );
    assert_eq!(js["recorded"], js["what_if"], "the same distributions");
    assert_eq!(
        f(&js, &["task_time", "estimated_s"]),
        f(&js, &["task_time", "recorded_s"])
    );
    assert!(f(&js, &["task_time", "recorded_s"]) > 3.0, "{js}");
    // One task time: the replay's is the controller's own (from the
    // path's start to its end), up to the stamp's rounding. This 5 s
    // recording ends before the first 10 s task does: both say so (the
    // times themselves are compared in whatif.rs's unit test).
    let ctl = read_json(&file.with_file_name("controller.json"));
    assert_eq!(js["task_time"]["finished"], ctl["finished"], "{js}\n{ctl}");
    if let Some(counted) = ctl["task_time_s"].as_f64() {
        let replayed = f(&js, &["task_time", "recorded_s"]);
        assert!(
            (replayed - counted).abs() < 1e-6,
            "replay {replayed} s, controller {counted} s"
        );
    }
    decoded_png(&out.join("timeline.png"));
}

#[test]
fn a_what_if_with_a_faster_human_adds_stops_and_draws_the_cell() {
    let file = shared_recording();
    let cfg = faster_human_config(file);
    let out = file.with_file_name("faster");
    let (text, lines) = replay(
        file,
        &[
            "--config",
            cfg.to_str().unwrap(),
            "--report",
            out.to_str().unwrap(),
            "--at",
            "2.5",
        ],
    );
    eprintln!("{text}");
    let js = read_json(&out.join("whatif.json"));
    // A what-if counts differences from the recording, not mismatches.
    assert!(!lines.contains_key("mismatches"), "{text}");
    let mismatches = num(&lines, "differences from the recording");
    assert_eq!(u(&js, &["replay", "mismatches"]), mismatches);
    let (rec_stops, wi_stops) = (
        u(&js, &["stops", "recorded"]),
        u(&js, &["stops", "what_if"]),
    );
    let (added, removed) = (
        u(&js, &["stops", "continue_to_stop"]),
        u(&js, &["stops", "stop_to_continue"]),
    );
    assert!(wi_stops > rec_stops, "{js}");
    assert!(added > 0, "{js}");
    // The counts agree with each other and with the mismatches: a flip is
    // an action that differs, which is a mismatch.
    assert_eq!(wi_stops, rec_stops + added - removed);
    let differs = u(&js, &["replay", "action_differs"]);
    assert!(added + removed <= differs && differs <= mismatches, "{js}");
    assert_eq!(num(&lines, "continue to stop"), added);
    // Larger zones: the radii grow by at least Δv_h · t_r at every moving check.
    let p50 = |who: &str| f(&js, &[who, "radius_max_m", "p50"]);
    assert!(p50("what_if") > p50("recorded") + 0.4 * 0.010, "{js}");
    assert!(f(&js, &["task_time", "estimated_s"]) >= f(&js, &["task_time", "recorded_s"]));
    assert_eq!(js["settings"]["what_if"]["human_speed_m_s"], 2.0);
    assert_eq!(js["settings"]["recorded"]["human_speed_m_s"], 1.6);
    decoded_png(&out.join("timeline.png"));
    // The cell at the check nearest 2.5 s.
    let cells: Vec<PathBuf> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("cell_2."))
        })
        .collect();
    assert_eq!(cells.len(), 1, "{cells:?}");
    decoded_png(&cells[0]);
    assert!(text.contains("cell: "), "{text}");
}

#[test]
fn at_outside_the_recording_is_an_error_naming_its_range() {
    let file = shared_recording();
    let out_dir = file.with_file_name("outside");
    for at in ["1000", "-5", "mono:1.0", "soon"] {
        let out = Command::new(env!("CARGO_BIN_EXE_ssm"))
            .arg("replay")
            .arg(file)
            .args(["--report", out_dir.to_str().unwrap(), "--at", at])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "--at {at}: {err}");
        if at == "soon" {
            assert!(err.contains("not a time"), "{err}");
        } else {
            assert!(
                err.contains("outside the recording") && err.contains("from 0 to"),
                "--at {at}: {err}"
            );
        }
    }
}
