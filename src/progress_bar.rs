//! The `neumann` binary's progress display: an indicatif bar on stderr.

use neumann::render::{Progress, ProgressUnit};
use std::sync::OnceLock;

/// A progress bar created when the render starts.
#[derive(Default)]
pub struct Bar {
    bar: OnceLock<indicatif::ProgressBar>,
    per_tile: std::sync::atomic::AtomicBool,
}

impl Progress for Bar {
    fn start(&self, total: u64, unit: ProgressUnit) {
        let label = match unit {
            ProgressUnit::Tiles => "tiles",
            ProgressUnit::Deciseconds => "×0.1 s",
        };
        let b = indicatif::ProgressBar::new(total);
        let style = indicatif::ProgressStyle::with_template(&format!(
            "{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {label} ETA {{eta}} {{msg}}"
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
        b.set_style(style);
        self.per_tile.store(
            unit == ProgressUnit::Tiles,
            std::sync::atomic::Ordering::Relaxed,
        );
        let _ = self.bar.set(b);
    }

    fn tile_done(&self, rays_per_second: f64) {
        if let Some(b) = self.bar.get() {
            b.set_message(format!("{:.2} Mrays/s", rays_per_second / 1e6));
            if self.per_tile.load(std::sync::atomic::Ordering::Relaxed) {
                b.inc(1);
            }
        }
    }

    fn set_position(&self, pos: u64) {
        if let Some(b) = self.bar.get() {
            b.set_position(pos);
        }
    }

    fn finish(&self) {
        if let Some(b) = self.bar.get() {
            b.finish();
        }
    }
}
