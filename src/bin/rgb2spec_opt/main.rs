//! Generate the Jakob–Hanika RGB → spectrum coefficient table for sRGB (CIE 1931 2°, D65) with
//! our own optimiser ([`fit`]), matching Mitsuba 3.9.1's `srgb.coeff`. The renderer embeds the
//! table written here (`data/srgb.rgb2spec`, read by `neumann::spectrum::rgb2spec`); the fitter
//! itself is not part of the library.
//!
//! ```text
//! cargo run --release --bin rgb2spec_opt -- [--res 64] [--output data/srgb.rgb2spec]
//! ```

use std::path::PathBuf;
use std::time::Instant;

mod fit;

use clap::Parser;
use fit::optimise;
use indicatif::{ProgressBar, ProgressStyle};

#[derive(Parser)]
#[command(
    about = "Fit the sRGB Jakob–Hanika coefficient table (Mitsuba's rgb2spec_opt conditions)"
)]
struct Args {
    /// Grid resolution per axis.
    #[arg(long, default_value_t = 64)]
    res: usize,
    /// Output file.
    #[arg(long, default_value = "data/srgb.rgb2spec")]
    output: PathBuf,
}

fn main() -> std::io::Result<()> {
    let args = Args::parse();
    if args.res < 6 {
        eprintln!("--res must be at least 6");
        std::process::exit(2);
    }
    let bar = ProgressBar::new(3 * args.res as u64);
    bar.set_style(
        ProgressStyle::with_template("fitting {bar:40} {pos}/{len} slices, {elapsed} (eta {eta})")
            .unwrap(),
    );
    let t0 = Instant::now();
    let table = optimise(args.res, || bar.inc(1));
    bar.finish_and_clear();
    let secs = t0.elapsed().as_secs_f64();
    let bytes = table.to_bytes();
    std::fs::write(&args.output, &bytes)?;
    println!(
        "wrote {} ({} bytes, {}³ × 3 entries) in {:.1} s on {} threads",
        args.output.display(),
        bytes.len(),
        args.res,
        secs,
        rayon::current_num_threads()
    );
    Ok(())
}
