//! `pnvs eval`: score view synthesis methods on PNVS-format data.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use anyhow::Result;
use pnvs_formats::dataset::Axes;
use pnvs_tools::eval::{self, EvalSpec, Method};
use pnvs_tools::warp::WarpSettings;
use pnvs_tools::{files, samples};

use crate::common::{ZBufferArgs, load_models, threads};

#[derive(clap::Args)]
pub struct EvalArgs {
    /// Dataset folder of one set (repeat for easy and hard); labelled by its folder name.
    #[arg(long, required = true)]
    pub data: Vec<PathBuf>,
    /// Split to evaluate.
    #[arg(long, default_value = "val")]
    pub split: String,
    /// Methods (comma-separated).
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "geometry,geometry-fill"
    )]
    pub methods: Vec<Method>,
    /// Camera axes in terms of the dataset's world axes, e.g. -y,x,z.
    #[arg(long, default_value = "x,y,z")]
    pub axes: Axes,
    /// Stop at the first bad sample instead of reporting it and going on.
    #[arg(long)]
    pub strict: bool,
    /// At most this many targets per set.
    #[arg(long)]
    pub limit: Option<usize>,
    /// Downsample panoramas by this factor first (2: 512×1024 → 256×512, the paper's input).
    #[arg(long, default_value_t = 1)]
    pub downsample: usize,
    #[command(flatten)]
    pub zbuffer: ZBufferArgs,
    /// Per-image CSV output.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Worker threads [default: all cores].
    #[arg(long)]
    pub threads: Option<usize>,
    /// Folder of the learned methods' networks (encoder.onnx, depth.onnx, upsample.onnx, synth.onnx,
    /// model.json) [default: the trained networks built into pnvs].
    #[arg(long)]
    pub models: Option<PathBuf>,
    /// Suffix of the learned methods' names in the table (e.g. --tag=-no-prior for an ablation).
    #[arg(long, default_value = "", allow_hyphen_values = true)]
    pub tag: String,
    /// Oracle analysis: replace this fraction of G_D's readings, those farthest from the true
    /// depth (relative error on the networks' grid), by the true depth, for the methods that
    /// splat G_D's depth (`depth-fill`, `depth-fill-full`, `pnvs`, `pnvs-full`; their names get
    /// `-oracle<N>%`): how much of the gap to the true depth G_D's worst readings hold.
    #[arg(long, value_parser = oracle_fraction)]
    pub depth_oracle: Option<f64>,
}

fn oracle_fraction(s: &str) -> Result<f64, String> {
    let f: f64 = s.parse().map_err(|e| format!("{e}"))?;
    if f > 0.0 && f <= 1.0 {
        Ok(f)
    } else {
        Err(format!("{f} is not a fraction in (0, 1]"))
    }
}

/// Runs `pnvs eval`: prints the table, writes the CSV.
///
/// # Errors
/// When the networks or a split cannot be read, with `--strict` at the first bad sample.
pub fn run(args: EvalArgs) -> Result<()> {
    let methods = args.methods;
    let models = if methods.iter().any(|m| m.needs_models()) {
        Some(Arc::new(load_models(args.models.as_deref())?))
    } else {
        None
    };
    anyhow::ensure!(args.downsample >= 1, "--downsample must be at least 1");
    let spec = EvalSpec {
        data: args.data.clone(),
        split: args.split,
        methods: methods.clone(),
        axes: args.axes,
        strict: args.strict,
        limit: args.limit,
        downsample: args.downsample,
        settings: WarpSettings {
            splat: args.zbuffer.options()?,
            ..WarpSettings::default()
        },
        models,
        tag: args.tag.clone(),
        depth_oracle: args.depth_oracle,
    };
    let started = Instant::now();
    let (scores, bad) = eval::run(&spec, threads(args.threads))?;
    let sets: Vec<String> = args.data.iter().map(|d| samples::set_label(d)).collect();
    let labels: Vec<String> = methods.iter().map(|&m| spec.label(m)).collect();
    print!("{}", eval::table(&scores, &sets, &labels));
    println!(
        "{} bad samples, {:.1} s",
        bad.len(),
        started.elapsed().as_secs_f64()
    );
    if let Some(path) = &args.csv {
        files::save_text(path, &eval::csv(&scores))?;
        println!("per-image scores: {}", path.display());
    }
    Ok(())
}
