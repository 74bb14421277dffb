//! The Foxglove view of a recording (docs/foxglove.md) over real
//! processes: `ssm record --foxglove` writes one `foxglove.SceneUpdate`,
//! `foxglove.FrameTransforms` and check record per command beside the raw
//! channels (which replay as before); `ssm record --live` serves the same
//! scene over Foxglove's WebSocket protocol. Timing and size numbers
//! are printed, not asserted.
#![allow(clippy::unwrap_used, clippy::panic)] // test code

mod common;

use common::{Proc, read_json, scratch, shipped_config, unique_prefix};
use foxglove::Decode;
use foxglove::schemas::{FrameTransforms, SceneUpdate};
use ssm_runtime::recording::{self, scene};
use ssm_shm_types::SafetyCommand;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// One scenario at a time (real-time processes, two cores).
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

/// `ssm record` on `prefix` into `out` with `extra`, started and
/// subscribed (its file exists).
fn start_recorder(dir: &Path, tag: &str, prefix: &str, out: &Path, extra: &[&str]) -> Proc {
    common::recorder(dir, tag, prefix, out, out, extra)
}

/// The service, the tracker and (if `controller_s`) the mock controller
/// running the reference task for that long, repeated.
fn peers(dir: &Path, prefix: &str, controller_s: Option<&str>) -> Vec<Proc> {
    let d = dir.to_str().unwrap();
    let mut v = vec![
        Proc::start(
            dir,
            "serve",
            &[
                "serve",
                "--prefix",
                prefix,
                "--config",
                shipped_config(),
                "--report",
                d,
            ],
            &[],
        ),
        Proc::start(
            dir,
            "tracker",
            &["mock-tracker", "--prefix", prefix, "--seconds", "60"],
            &[],
        ),
    ];
    if let Some(s) = controller_s {
        v.push(Proc::start(
            dir,
            "controller",
            &[
                "mock-controller",
                "--prefix",
                prefix,
                "--config",
                shipped_config(),
                "--report",
                d,
                "--seconds",
                s,
                "--repeat",
            ],
            &[],
        ));
    }
    v
}

/// The model the shipped settings name.
fn shipped_model() -> ssm_core::RobotModel {
    let cfg = ssm_model::files::load_config(shipped_config()).unwrap();
    let path = Path::new(shipped_config())
        .parent()
        .unwrap()
        .join(&cfg.model);
    ssm_model::files::load_model(path).unwrap()
}

/// Messages per topic of a finished file, and its summary.
fn read_back(file: &Path) -> (BTreeMap<String, Vec<mcap::Message<'static>>>, mcap::Summary) {
    let buf = std::fs::read(file).unwrap();
    let summary = mcap::Summary::read(&buf).unwrap().expect("a summary");
    let mut by_topic: BTreeMap<String, Vec<_>> = BTreeMap::new();
    for m in mcap::MessageStream::new(&buf).unwrap() {
        let m = m.unwrap();
        by_topic.entry(m.channel.topic.clone()).or_default().push(m);
    }
    (by_topic, summary)
}

/// Topic → (schema name, schema encoding, message encoding).
fn channels(s: &mcap::Summary) -> BTreeMap<String, (String, String, String)> {
    s.channels
        .values()
        .map(|c| {
            let sc = c.schema.as_ref().expect("a schema");
            (
                c.topic.clone(),
                (
                    sc.name.clone(),
                    sc.encoding.clone(),
                    c.message_encoding.clone(),
                ),
            )
        })
        .collect()
}

/// The zone entities of a scene, in order.
fn zones(s: &SceneUpdate) -> Vec<&foxglove::schemas::SceneEntity> {
    s.entities
        .iter()
        .filter(|e| e.id.starts_with(scene::ZONE_ENTITY_PREFIX))
        .collect()
}

/// The zones of `scene` are the model's capsules with `c`'s radii.
fn zones_match(scene_msg: &SceneUpdate, c: &SafetyCommand, n_ssl: usize) {
    let z = zones(scene_msg);
    assert_eq!(z.len(), n_ssl, "one zone entity per robot capsule");
    assert_eq!(c.num_radii as usize, n_ssl);
    for (k, e) in z.iter().enumerate() {
        assert_eq!(e.id, format!("{}{k}", scene::ZONE_ENTITY_PREFIX));
        assert_eq!(e.frame_id, scene::BASE_FRAME);
        let d = e.spheres.first().expect("a sphere").size.unwrap();
        assert!(
            (d.x - 2.0 * c.radii[k]).abs() < 1e-12,
            "zone {k}: {} vs 2 × {}",
            d.x,
            c.radii[k]
        );
        for cyl in &e.cylinders {
            assert!((cyl.size.unwrap().x - 2.0 * c.radii[k]).abs() < 1e-12);
        }
        let col = e.spheres[0].color.unwrap();
        let want = scene::ZoneState::of(c).rgba();
        assert_eq!([col.r, col.g, col.b], [want[0], want[1], want[2]]);
        assert!(col.a < 1.0, "zones are translucent");
    }
    for id in [
        scene::ROBOT_ENTITY,
        scene::HUMANS_ENTITY,
        scene::STATUS_ENTITY,
    ] {
        assert!(scene_msg.entities.iter().any(|e| e.id == id), "{id}");
    }
}

#[test]
fn a_foxglove_recording_has_a_scene_per_command_beside_the_raw_channels() {
    let _one = serial();
    let prefix = unique_prefix("fox");
    let dir = scratch(&prefix);
    let fox_file = dir.join("fox.mcap");
    let raw_file = dir.join("raw.mcap");
    // Two recorders of the same run: with the view and without.
    let mut fox = start_recorder(&dir, "record_fox", &prefix, &fox_file, &["--foxglove"]);
    let mut raw = start_recorder(&dir, "record_raw", &prefix, &raw_file, &[]);
    let mut p = peers(&dir, &prefix, Some("5"));
    let ctl = p.last_mut().unwrap();
    let status = ctl
        .wait_exit(Duration::from_secs(60))
        .expect("controller ends");
    assert!(status.success(), "{}", ctl.log());
    for q in p.iter_mut().rev().skip(1) {
        assert!(q.terminate().success(), "{}", q.log());
    }
    assert!(fox.terminate().success(), "{}", fox.log());
    assert!(raw.terminate().success(), "{}", raw.log());
    let fox_summary = read_json(&dir.join("record_fox.json"));
    let raw_summary = read_json(&dir.join("record_raw.json"));

    let model = shipped_model();
    let n_ssl = model.ssl.len();
    let (by_topic, summary) = read_back(&fox_file);
    let ch = channels(&summary);
    let c_struct = |name: &str| {
        (
            name.to_owned(),
            recording::SCHEMA_ENCODING.to_owned(),
            recording::MESSAGE_ENCODING.to_owned(),
        )
    };
    let pb = |name: &str| {
        (
            name.to_owned(),
            "protobuf".to_owned(),
            "protobuf".to_owned(),
        )
    };
    let want: BTreeMap<String, (String, String, String)> = [
        ("/ssm/command", c_struct("ssm::SafetyCommand::v3")),
        ("/ssm/human", c_struct("ssm::HumanState::v3")),
        ("/ssm/path", c_struct("ssm::PathMessage::v3")),
        ("/ssm/robot_state", c_struct("ssm::RobotState::v3")),
        (scene::SCENE_TOPIC, pb("foxglove.SceneUpdate")),
        (scene::TF_TOPIC, pb("foxglove.FrameTransforms")),
        (
            scene::CHECK_TOPIC,
            (
                "ssm.view.Check".to_owned(),
                "jsonschema".to_owned(),
                "json".to_owned(),
            ),
        ),
    ]
    .into_iter()
    .map(|(t, v)| (t.to_owned(), v))
    .collect();
    assert_eq!(ch, want);
    // The schema data is the descriptor Foxglove decodes with.
    let sd = summary
        .channels
        .values()
        .find(|c| c.topic == scene::SCENE_TOPIC)
        .and_then(|c| c.schema.clone())
        .unwrap();
    assert!(!sd.data.is_empty());

    // One view per command, in step with it.
    let commands = &by_topic["/ssm/command"];
    let scenes = &by_topic[scene::SCENE_TOPIC];
    let tfs = &by_topic[scene::TF_TOPIC];
    let checks = &by_topic[scene::CHECK_TOPIC];
    assert!(!commands.is_empty());
    assert_eq!(scenes.len(), commands.len());
    assert_eq!(tfs.len(), commands.len());
    assert_eq!(checks.len(), commands.len());
    assert_eq!(
        fox_summary["scenes"].as_u64().unwrap(),
        commands.len() as u64
    );
    assert_eq!(fox_summary["scene_errors"], 0);
    let mut moving = 0;
    for (i, m) in commands.iter().enumerate() {
        let c: SafetyCommand = recording::from_bytes(&m.data).expect("size");
        assert_eq!(scenes[i].log_time, m.log_time);
        assert_eq!(scenes[i].publish_time, c.stamp_ns);
        let check: serde_json::Value = serde_json::from_slice(&checks[i].data).unwrap();
        assert_eq!(check["seq"].as_u64().unwrap(), c.seq);
        if c.num_radii == 0 {
            continue;
        }
        // Decode every scene of a check that placed zones.
        let s = SceneUpdate::decode(&scenes[i].data[..]).unwrap();
        zones_match(&s, &c, n_ssl);
        let tf = FrameTransforms::decode(&tfs[i].data[..]).unwrap();
        assert_eq!(tf.transforms.len(), model.dof + 1);
        assert_eq!(tf.transforms[0].parent_frame_id, scene::BASE_FRAME);
        assert_eq!(
            tf.transforms.last().unwrap().child_frame_id,
            scene::FLANGE_FRAME
        );
        moving += 1;
    }
    assert!(moving > 0, "checks with zones");

    // The raw channels are what they were: the replay reads the file as
    // it reads one without the view, and the plain recorder's file has
    // the four raw channels only.
    let out = Command::new(env!("CARGO_BIN_EXE_ssm"))
        .arg("replay")
        .arg(&fox_file)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{text}");
    assert!(text.lines().any(|l| l == "mismatches: 0"), "{text}");
    let (raw_topics, raw_mcap) = read_back(&raw_file);
    assert_eq!(channels(&raw_mcap).len(), 4);
    assert!(!raw_topics.contains_key(scene::SCENE_TOPIC));

    let secs = |s: &serde_json::Value| s["seconds"].as_f64().unwrap();
    let cpu = |s: &serde_json::Value| s["cpu_s"].as_f64().unwrap();
    let size = |p: &PathBuf| std::fs::metadata(p).unwrap().len() as f64;
    eprintln!(
        "same run, {} commands: with the view CPU {:.2} s over {:.1} s ({:.1} %), {:.2} MB/min; raw only CPU {:.2} s over {:.1} s ({:.1} %), {:.2} MB/min",
        commands.len(),
        cpu(&fox_summary),
        secs(&fox_summary),
        100.0 * cpu(&fox_summary) / secs(&fox_summary),
        size(&fox_file) / secs(&fox_summary) * 60.0 / 1e6,
        cpu(&raw_summary),
        secs(&raw_summary),
        100.0 * cpu(&raw_summary) / secs(&raw_summary),
        size(&raw_file) / secs(&raw_summary) * 60.0 / 1e6,
    );
}

/// The port `ssm record --live` printed.
fn live_port(rec: &Proc) -> u16 {
    let log = rec.log();
    let tail = log
        .split("live view at ws://127.0.0.1:")
        .nth(1)
        .unwrap_or_else(|| panic!("no live view line:\n{log}"));
    tail.split(|c: char| !c.is_ascii_digit())
        .next()
        .unwrap()
        .parse()
        .unwrap()
}

#[test]
fn the_live_view_sends_scene_updates_over_foxglove_websocket() {
    use tungstenite::Message;
    use tungstenite::client::IntoClientRequest;
    let _one = serial();
    let prefix = unique_prefix("foxlive");
    let dir = scratch(&prefix);
    let file = dir.join("live.mcap");
    let mut rec = start_recorder(&dir, "record", &prefix, &file, &["--live", "--port", "0"]);
    let port = live_port(&rec);
    let _p = peers(&dir, &prefix, Some("20"));

    let url = format!("ws://127.0.0.1:{port}");
    let mut req = url.as_str().into_client_request().unwrap();
    req.headers_mut()
        .insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
    let stream = std::net::TcpStream::connect(("127.0.0.1", port)).unwrap();
    stream
        .set_read_timeout(Some(Duration::from_millis(500)))
        .unwrap();
    let (mut ws, resp) = tungstenite::client(req, stream).unwrap();
    assert_eq!(
        resp.headers()
            .get("Sec-WebSocket-Protocol")
            .map(|v| v.to_str().unwrap()),
        Some("foxglove.sdk.v1")
    );
    let n_ssl = shipped_model().ssl.len();
    let until = Instant::now() + Duration::from_secs(30);
    let mut server_info = false;
    let mut scene_channel: Option<u64> = None;
    let mut got = 0;
    while got < 3 {
        assert!(
            Instant::now() < until,
            "no scene update within 30 s (serverInfo {server_info}, channel {scene_channel:?}):\n{}",
            rec.log()
        );
        let msg = match ws.read() {
            Ok(m) => m,
            Err(tungstenite::Error::Io(e))
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                continue;
            }
            Err(e) => panic!("websocket: {e}"),
        };
        match msg {
            Message::Text(t) => {
                let v: serde_json::Value = serde_json::from_str(t.as_str()).unwrap();
                match v["op"].as_str() {
                    Some("serverInfo") => server_info = true,
                    Some("advertise") => {
                        for c in v["channels"].as_array().unwrap() {
                            if c["topic"] == scene::SCENE_TOPIC {
                                assert_eq!(c["schemaName"], "foxglove.SceneUpdate");
                                assert_eq!(c["encoding"], "protobuf");
                                let id = c["id"].as_u64().unwrap();
                                scene_channel = Some(id);
                                let sub = serde_json::json!({
                                    "op": "subscribe",
                                    "subscriptions": [{"id": 7, "channelId": id}],
                                });
                                ws.send(Message::text(sub.to_string())).unwrap();
                            }
                        }
                    }
                    _ => {}
                }
            }
            Message::Binary(b) => {
                // Message data: opcode 1, subscription id (u32 LE),
                // log time (u64 LE), the message.
                assert_eq!(b[0], 1, "opcode");
                assert_eq!(u32::from_le_bytes(b[1..5].try_into().unwrap()), 7);
                let s = SceneUpdate::decode(&b[13..]).unwrap();
                assert_eq!(zones(&s).len(), n_ssl);
                got += 1;
            }
            _ => {}
        }
    }
    assert!(server_info, "serverInfo first");
    let _ = ws.close(None);
    assert!(rec.terminate().success(), "{}", rec.log());
    eprintln!("live: {got} scene updates received on port {port}");
    // --live alone keeps the file raw.
    let (topics, _) = read_back(&file);
    assert!(!topics.contains_key(scene::SCENE_TOPIC));
}
