//! `ssm demo`: the product's one-command default. Starts `ssm serve`,
//! `ssm mock-tracker` and `ssm mock-controller` as three processes over
//! real shared memory, runs the reference task, stops the service and the
//! tracker, and prints a summary of the reports.

use anyhow::Context;
use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::{Duration, Instant};

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Robot model or robot file (a URDF arm, e.g.
    /// `config/robots/ur5.toml`), instead of the settings' `model`.
    #[arg(long)]
    model: Option<PathBuf>,
    /// Run this long, repeating the task forwards and backwards; without
    /// it, the demo ends when the reference task ends (10 s without
    /// stops, more with them). A positive number of seconds.
    #[arg(long, value_parser = positive_seconds, allow_hyphen_values = true)]
    seconds: Option<f64>,
    /// Payload mass bound in kg (default: the model file's).
    #[arg(long)]
    payload_max: Option<f64>,
    /// Where the reports go.
    #[arg(long, default_value = "report/demo")]
    report: PathBuf,
    /// Service settings.
    #[arg(long, default_value = "config/service.toml")]
    config: PathBuf,
    /// Safety checks per second, instead of the settings' `check.rate_hz`
    /// (e.g. 1000 for the soak run).
    #[arg(long)]
    rate_hz: Option<f64>,
    /// Scenario seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Record every sample into this MCAP file (`ssm record --foxglove`
    /// as a fourth process, started first and stopped last: the raw
    /// channels and the Foxglove view); replay it with `ssm replay FILE`.
    #[arg(long)]
    record: Option<PathBuf>,
}

/// `--seconds`: a positive, finite number (refused here, before any
/// process starts).
fn positive_seconds(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v > 0.0 && v.is_finite() => Ok(v),
        Ok(v) => Err(format!("{v} is not a positive number of seconds")),
        Err(_) => Err(format!("`{s}` is not a number of seconds")),
    }
}

/// What became of a child, in words.
fn outcome(status: Option<std::process::ExitStatus>, limit: f64) -> String {
    use std::os::unix::process::ExitStatusExt;
    match status {
        None => format!("did not finish within {limit:.0} s and was killed"),
        Some(s) => match (s.code(), s.signal()) {
            (Some(c), _) => format!("exited with code {c}"),
            (None, Some(sig)) => format!("was killed by signal {sig}"),
            (None, None) => "ended in an unknown way".to_owned(),
        },
    }
}

struct Guard(Vec<(&'static str, Child)>);

impl Drop for Guard {
    fn drop(&mut self) {
        for (_, c) in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

#[allow(unsafe_code)]
fn terminate(c: &Child) {
    // SAFETY: kill(2) on the pid of our own child, no memory involved.
    unsafe {
        libc::kill(c.id() as libc::pid_t, libc::SIGTERM);
    }
}

fn wait_for(c: &mut Child, limit: Duration) -> anyhow::Result<Option<std::process::ExitStatus>> {
    let t = Instant::now();
    while t.elapsed() < limit {
        if let Some(s) = c.try_wait()? {
            return Ok(Some(s));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    Ok(None)
}

fn read_json(p: &Path) -> anyhow::Result<serde_json::Value> {
    let t = std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
    Ok(serde_json::from_str(&t)?)
}

/// Run the subcommand.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let exe = std::env::current_exe().context("locating the ssm executable")?;
    let prefix = format!("demo{}", std::process::id());
    if ["service.json", "controller.json"]
        .iter()
        .any(|f| args.report.join(f).exists())
    {
        println!(
            "ssm demo: replacing the reports of an earlier run in {} (give another --report DIR to keep them)",
            args.report.display()
        );
    }
    std::fs::create_dir_all(&args.report)?;
    let report = args.report.to_string_lossy().into_owned();
    let config = args.config.to_string_lossy().into_owned();
    let payload: Vec<String> = args
        .payload_max
        .map(|p| vec!["--payload-max".into(), p.to_string()])
        .unwrap_or_default();
    let rate: Vec<String> = args
        .rate_hz
        .map(|r| vec!["--rate-hz".into(), r.to_string()])
        .unwrap_or_default();
    // Fail here, with the field named, rather than in a child.
    let cfg = super::load_config_rate(&args.config, args.rate_hz)?;
    let model = super::model_for(&args.config, &cfg, args.model.as_deref(), args.payload_max)?;
    println!("ssm demo: robot {} ({} joints)", model.name, model.dof);
    let model_arg: Vec<String> = args
        .model
        .as_ref()
        .map(|m| vec!["--model".into(), m.to_string_lossy().into_owned()])
        .unwrap_or_default();
    // Each child's log goes to DIR/<name>.log: the summary below stays a
    // summary, and a failure can quote its child's last line.
    let log_of = |name: &str| args.report.join(format!("{name}.log"));
    let log_file = |name: &str| -> anyhow::Result<std::fs::File> {
        let p = log_of(name);
        std::fs::File::create(&p).with_context(|| format!("creating {}", p.display()))
    };
    let spawn = |name: &str, extra: &[String]| -> anyhow::Result<Child> {
        Command::new(&exe)
            .arg(name)
            .args(["--prefix", &prefix])
            .args(extra)
            .stderr(log_file(name)?)
            .spawn()
            .with_context(|| format!("starting ssm {name}"))
    };
    println!("ssm demo: service, tracker and controller over shared memory (prefix {prefix}) ...");
    let mut guard = Guard(Vec::new());
    // Killed on an early return; stopped with SIGTERM at the end.
    let mut recorder = Guard(Vec::new());
    if let Some(out) = &args.record {
        let first = ssm_runtime::recording::segment_path(out, false, 1);
        let _ = std::fs::remove_file(&first);
        let mut rec_args: Vec<String> = vec![
            "--out".into(),
            out.to_string_lossy().into_owned(),
            "--config".into(),
            config.clone(),
            // A demo recording opens in Foxglove with its 3D view.
            "--foxglove".into(),
        ];
        rec_args.extend(rate.iter().cloned());
        rec_args.extend(model_arg.iter().cloned());
        let mut child = spawn("record", &rec_args)?;
        // Subscribed before anyone publishes: the recording has every sample.
        let t = Instant::now();
        while !first.exists() {
            anyhow::ensure!(
                child.try_wait()?.is_none(),
                "the recorder (ssm record) exited at start"
            );
            anyhow::ensure!(
                t.elapsed() < Duration::from_secs(20),
                "the recorder did not start within 20 s"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        println!("ssm demo: recording into {}", first.display());
        recorder.0.push(("record", child));
    }
    guard.0.push((
        "serve",
        spawn(
            "serve",
            &[
                "--config".into(),
                config.clone(),
                "--report".into(),
                report.clone(),
            ]
            .into_iter()
            .chain(rate.iter().cloned())
            .chain(model_arg.iter().cloned())
            .collect::<Vec<_>>(),
        )?,
    ));
    let seconds = args.seconds.unwrap_or(60.0);
    guard.0.push((
        "mock-tracker",
        spawn(
            "mock-tracker",
            &["--seconds".into(), (seconds + 15.0).to_string()]
                .into_iter()
                .chain(model_arg.iter().cloned())
                .collect::<Vec<_>>(),
        )?,
    ));
    let mut ctl_args = vec![
        "--config".into(),
        config,
        "--report".into(),
        report,
        "--seconds".into(),
        seconds.to_string(),
        "--seed".into(),
        args.seed.to_string(),
    ];
    ctl_args.extend(payload);
    ctl_args.extend(rate);
    ctl_args.extend(model_arg);
    if args.seconds.is_some() {
        ctl_args.push("--repeat".into());
    }
    let mut controller = Command::new(&exe)
        .arg("mock-controller")
        .args(["--prefix", &prefix])
        .args(&ctl_args)
        .stdout(std::process::Stdio::null())
        .stderr(log_file("mock-controller")?)
        .spawn()
        .context("starting ssm mock-controller")?;
    let status = wait_for(&mut controller, Duration::from_secs_f64(seconds + 20.0))?;
    if status.is_none() {
        let _ = controller.kill();
    }
    for (_, c) in &guard.0 {
        terminate(c);
    }
    for (name, c) in &mut guard.0 {
        if wait_for(c, Duration::from_secs(5))?.is_none() {
            eprintln!("ssm demo: {name} did not stop on SIGTERM; killing it");
            let _ = c.kill();
        }
    }
    guard.0.clear();
    if let Some((_, mut r)) = recorder.0.pop() {
        // Last, so that the final commands are in the recording.
        terminate(&r);
        if wait_for(&mut r, Duration::from_secs(10))?.is_none() {
            eprintln!("ssm demo: record did not stop on SIGTERM; killing it");
            let _ = r.kill();
            let _ = r.wait();
        }
    }
    if !status.is_some_and(|s| s.success()) {
        let log = log_of("mock-controller");
        let last = std::fs::read_to_string(&log)
            .ok()
            .and_then(|t| {
                t.lines()
                    .rev()
                    .find(|l| !l.trim().is_empty())
                    .map(str::to_owned)
            })
            .unwrap_or_default();
        anyhow::bail!(
            "the mock controller (ssm mock-controller) {}: {last} (log: {})",
            outcome(status, seconds + 20.0),
            log.display()
        );
    }
    let svc = read_json(&args.report.join("service.json"))?;
    // The daemon writes JSON only; the picture is drawn here, offline.
    super::plot_latency::draw(&args.report)?;
    let ctl = read_json(&args.report.join("controller.json"))?;
    let f = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
    println!();
    let finished = if ctl["finished"].as_bool() == Some(true) {
        format!(
            "finished in {:.2} s (10 s without stops)",
            f(&ctl["task_time_s"])
        )
    } else {
        format!("not finished within {seconds:.0} s")
    };
    println!(
        "  task:        {finished}, {} stops ({} by the watchdog, {} without a usable plan)",
        ctl["stops_executed"], ctl["watchdog_stops"], ctl["unplanned_stops"]
    );
    println!(
        "  time lost:   stopping {:.2} s, at rest {:.2} s, restarting {:.2} s: {:.1} % of the time on the task ({:.1} / {:.1} / {:.1} %)",
        f(&ctl["time_stopping_s"]),
        f(&ctl["time_at_rest_s"]),
        f(&ctl["time_restarting_s"]),
        100.0 * f(&ctl["interrupted_fraction"]),
        100.0 * f(&ctl["stopping_fraction"]),
        100.0 * f(&ctl["rest_fraction"]),
        100.0 * f(&ctl["restarting_fraction"])
    );
    println!(
        "  service:     {} checks, {} deadline misses, {} stop commands",
        svc["checks"], svc["deadline_misses"], svc["stop_commands"]
    );
    let p = |v: &serde_json::Value| {
        format!(
            "p50 {:.0} / p99 {:.0} / p99.9 {:.0} / max {:.0} µs",
            f(&v["p50"]),
            f(&v["p99"]),
            f(&v["p999"]),
            f(&v["max"])
        )
    };
    println!("  check time:  {}", p(&svc["check_us"]));
    println!("  jitter:      {}", p(&svc["jitter_us"]));
    println!(
        "  round trip:  {}  (state published -> command answering it, polled at 1 kHz)",
        p(&ctl["round_trip_us"])
    );
    let reasons: Vec<String> = svc["reasons"]
        .as_object()
        .map(|m| {
            m.iter()
                .filter(|(_, n)| n.as_u64().is_some_and(|n| n > 0))
                .map(|(k, n)| format!("{k} {n}"))
                .collect()
        })
        .unwrap_or_default();
    println!("  reasons:     {} (the rest 0)", reasons.join(", "));
    println!(
        "  memory:      service resident {} KiB after setup, {} KiB at the first summary, {} KiB at the end",
        svc["rss_kib_setup"], svc["rss_kib_warm"], svc["rss_kib_end"]
    );
    println!(
        "  reports:     {}/service.json, service_latency.png, controller.json",
        args.report.display()
    );
    println!(
        "  logs:        {}/serve.log, mock-tracker.log, mock-controller.log{}",
        args.report.display(),
        if args.record.is_some() {
            ", record.log"
        } else {
            ""
        }
    );
    Ok(())
}
