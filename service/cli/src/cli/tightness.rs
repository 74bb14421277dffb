//! `ssm tightness`: enclosure width ÷ sampled-hull width per method and joint.

use rand::SeedableRng;
use ssm_lab::tightness_report;
use std::path::PathBuf;

/// Arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Robot model file.
    #[arg(long, default_value = "config/panda.toml")]
    model: PathBuf,
    /// Payload mass bound in kg (default: the model file's).
    #[arg(long)]
    payload_max: Option<f64>,
    /// Random states to evaluate.
    #[arg(long, default_value_t = 1000)]
    states: usize,
    /// Parameter sets sampled per state (half of them box vertices).
    #[arg(long, default_value_t = 256)]
    samples: usize,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

/// Run the subcommand.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let model = super::load_model(&args.model, "--model", args.payload_max)?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(args.seed);
    let r = tightness_report(&model, &mut rng, args.states, args.samples);
    if args.json {
        println!("{}", serde_json::to_string(&r)?);
        return Ok(());
    }
    println!(
        "enclosure width / inner-estimate width ({} states x ({} random + 14 extremal) parameter sets, payload [0, {}] kg, misses {})",
        r.states, r.samples, model.payload.mass_max, r.misses
    );
    println!(
        "| joint | IA-RNEA mean / max | barycentric box mean / max | service (robust) mean / max | random-sample hull / inner, mean |"
    );
    println!("|---|---|---|---|---|");
    for i in 0..r.robust.len() {
        let (a, b, c, d) = (
            &r.interval_rnea[i],
            &r.bary_box[i],
            &r.robust[i],
            &r.random_hull[i],
        );
        println!(
            "| {} | {:.3} / {:.3} | {:.3} / {:.3} | {:.4} / {:.4} | {:.3} |",
            i + 1,
            a.mean,
            a.max,
            b.mean,
            b.max,
            c.mean,
            c.max,
            d.mean
        );
    }
    Ok(())
}
