//! The `neumann` binary's progress display: an indicatif bar on stderr.

use neumann::render::{Progress, ProgressUnit};
use std::sync::OnceLock;

/// A progress bar created when the render starts, with whether it counts tiles.
#[derive(Default)]
pub struct Bar(OnceLock<(indicatif::ProgressBar, bool)>);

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
        let _ = self.0.set((b, unit == ProgressUnit::Tiles));
    }

    fn tile_done(&self, rays_per_second: f64) {
        if let Some((b, per_tile)) = self.0.get() {
            b.set_message(format!("{:.2} Mrays/s", rays_per_second / 1e6));
            if *per_tile {
                b.inc(1);
            }
        }
    }

    fn set_position(&self, pos: u64) {
        if let Some((b, _)) = self.0.get() {
            b.set_position(pos);
        }
    }

    fn finish(&self) {
        if let Some((b, _)) = self.0.get() {
            b.finish();
        }
    }
}
