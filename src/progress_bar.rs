//! The `neumann` binary's progress display: an indicatif bar on stderr.

use neumann::render::{Progress, ProgressUnit};
use std::sync::OnceLock;

/// The progress of one image on stderr, created when the render starts: an indicatif bar on a
/// terminal; without one (a farm's log file, a pipe), plain lines with the percentage, the rate
/// and the ETA, at every tenth of the render and at least every 30 s.
#[derive(Default)]
pub struct Bar(OnceLock<Display>);

enum Display {
    /// The bar, and whether it counts tiles.
    Bar(indicatif::ProgressBar, bool),
    Lines(std::sync::Mutex<Lines>),
}

struct Lines {
    total: u64,
    per_tile: bool,
    pos: u64,
    rays_per_second: f64,
    start: std::time::Instant,
    last_log: std::time::Instant,
    /// The tenths of the render logged so far.
    tenths: u64,
}

impl Lines {
    fn update(&mut self) {
        let tenths = 10 * self.pos.min(self.total) / self.total;
        if tenths > self.tenths || self.last_log.elapsed().as_secs() >= 30 {
            self.tenths = tenths;
            self.last_log = std::time::Instant::now();
            let f = (self.pos as f64 / self.total as f64).min(1.0);
            let t = self.start.elapsed().as_secs_f64();
            let eta = match f > 0.0 {
                true => hms(std::time::Duration::from_secs_f64(t * (1.0 - f) / f)),
                false => "?".into(),
            };
            eprintln!(
                "neumann: {:.0} %, {:.2} Mrays/s, ETA {eta}",
                100.0 * f,
                self.rays_per_second / 1e6
            );
        }
    }
}

impl Progress for Bar {
    fn start(&self, total: u64, unit: ProgressUnit) {
        use std::io::IsTerminal;
        let per_tile = unit == ProgressUnit::Tiles;
        if !std::io::stderr().is_terminal() {
            let now = std::time::Instant::now();
            let _ = self.0.set(Display::Lines(std::sync::Mutex::new(Lines {
                total: total.max(1),
                per_tile,
                pos: 0,
                rays_per_second: 0.0,
                start: now,
                last_log: now,
                tenths: 0,
            })));
            return;
        }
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
        let _ = self.0.set(Display::Bar(b, per_tile));
    }

    fn tile_done(&self, rays_per_second: f64) {
        match self.0.get() {
            Some(Display::Bar(b, per_tile)) => {
                b.set_message(format!("{:.2} Mrays/s", rays_per_second / 1e6));
                if *per_tile {
                    b.inc(1);
                }
            }
            Some(Display::Lines(l)) => {
                let mut l = l.lock().unwrap();
                l.rays_per_second = rays_per_second;
                if l.per_tile {
                    l.pos += 1;
                    l.update();
                }
            }
            None => {}
        }
    }

    fn set_position(&self, pos: u64) {
        match self.0.get() {
            Some(Display::Bar(b, _)) => b.set_position(pos),
            Some(Display::Lines(l)) => {
                let mut l = l.lock().unwrap();
                l.pos = pos;
                l.update();
            }
            None => {}
        }
    }

    fn finish(&self) {
        if let Some(Display::Bar(b, _)) = self.0.get() {
            b.finish();
        }
    }
}

/// Bar units per frame of a sequence.
const STEPS: u64 = 1000;

/// The progress of a frame sequence: one bar over all frames to render, labelled "frame i/N",
/// whose ETA is the whole sequence's. Without a terminal on stderr there is no bar: each frame
/// logs a line (see [`Sequence::line`]) and a long frame a line every 30 s, with the sequence's
/// percentage and ETA. Quiet: nothing at all.
pub struct Sequence {
    /// Frames to render.
    n: u32,
    quiet: bool,
    start: std::time::Instant,
    bar: Option<indicatif::ProgressBar>,
    state: std::sync::Mutex<FrameState>,
}

struct FrameState {
    /// Index of the frame being rendered among the `n`, and its number.
    index: u32,
    frame: u32,
    /// Progress within the frame: `pos` of `total` units, counted per tile or set.
    total: u64,
    pos: u64,
    per_tile: bool,
    last_log: std::time::Instant,
    rays_per_second: f64,
}

impl Sequence {
    pub fn new(n: u32, quiet: bool) -> Self {
        use std::io::IsTerminal;
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let b = indicatif::ProgressBar::new(n as u64 * STEPS);
            let style = indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] {prefix} {percent}% ETA {eta} {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
            b.set_style(style);
            b
        });
        let now = std::time::Instant::now();
        Self {
            n,
            quiet,
            start: now,
            bar,
            state: std::sync::Mutex::new(FrameState {
                index: 0,
                frame: 0,
                total: 1,
                pos: 0,
                per_tile: true,
                last_log: now,
                rays_per_second: 0.0,
            }),
        }
    }

    /// Frame `frame`, the `index`-th (from 0) of the sequence's frames to render, starts.
    pub fn begin(&self, index: u32, frame: u32) {
        let mut st = self.state.lock().unwrap();
        st.index = index;
        st.frame = frame;
        st.pos = 0;
        st.last_log = std::time::Instant::now();
        if let Some(b) = &self.bar {
            b.set_prefix(self.label(index, frame));
            b.set_position(index as u64 * STEPS);
        }
    }

    /// "frame i/N (#f)": the i-th of the N frames to render, frame number f.
    pub fn label(&self, index: u32, frame: u32) -> String {
        format!("frame {}/{} (#{frame})", index + 1, self.n)
    }

    /// The fraction of the sequence done and the time left at the rate so far.
    pub fn done_and_eta(&self) -> (f64, Option<std::time::Duration>) {
        let st = self.state.lock().unwrap();
        self.fraction_eta(&st)
    }

    fn fraction_eta(&self, st: &FrameState) -> (f64, Option<std::time::Duration>) {
        let within = (st.pos as f64 / st.total as f64).min(1.0);
        let f = ((st.index as f64 + within) / self.n as f64).min(1.0);
        let t = self.start.elapsed().as_secs_f64();
        let eta = (f > 0.0).then(|| std::time::Duration::from_secs_f64(t * (1.0 - f) / f));
        (f, eta)
    }

    /// "sequence 40 %, ETA 0:01:10".
    pub fn summary(&self) -> String {
        let (f, eta) = self.done_and_eta();
        summary(f, eta)
    }

    /// The `index`-th frame is done (its outputs written).
    pub fn end(&self, index: u32) {
        let mut st = self.state.lock().unwrap();
        st.index = index + 1;
        st.pos = 0;
        if let Some(b) = &self.bar {
            b.set_position((index as u64 + 1) * STEPS);
        }
    }

    /// A log line on stderr (above the bar if there is one); nothing when quiet.
    pub fn line(&self, msg: &str) {
        if self.quiet {
            return;
        }
        match &self.bar {
            Some(b) => b.println(msg),
            None => eprintln!("{msg}"),
        }
    }

    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish();
        }
    }

    fn update(&self, st: &mut FrameState) {
        match &self.bar {
            Some(b) => {
                b.set_position(st.index as u64 * STEPS + st.pos.min(st.total) * STEPS / st.total)
            }
            None if !self.quiet && st.last_log.elapsed().as_secs() >= 30 => {
                st.last_log = std::time::Instant::now();
                let (f, eta) = self.fraction_eta(st);
                eprintln!(
                    "neumann: {}: {:.0} % of the frame, {:.2} Mrays/s; {}",
                    self.label(st.index, st.frame),
                    100.0 * (st.pos as f64 / st.total as f64).min(1.0),
                    st.rays_per_second / 1e6,
                    summary(f, eta)
                );
            }
            None => {}
        }
    }
}

fn summary(f: f64, eta: Option<std::time::Duration>) -> String {
    match eta {
        Some(d) => format!("sequence {:.0} %, ETA {}", 100.0 * f, hms(d)),
        None => format!("sequence {:.0} %", 100.0 * f),
    }
}

/// A duration as H:MM:SS.
pub fn hms(d: std::time::Duration) -> String {
    let s = d.as_secs_f64().round() as u64;
    format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
}

impl Progress for Sequence {
    fn start(&self, total: u64, unit: ProgressUnit) {
        let mut st = self.state.lock().unwrap();
        st.total = total.max(1);
        st.pos = 0;
        st.per_tile = unit == ProgressUnit::Tiles;
    }

    fn tile_done(&self, rays_per_second: f64) {
        let mut st = self.state.lock().unwrap();
        if st.per_tile {
            st.pos += 1;
        }
        st.rays_per_second = rays_per_second;
        if let Some(b) = &self.bar {
            b.set_message(format!("{:.2} Mrays/s", rays_per_second / 1e6));
        }
        self.update(&mut st);
    }

    fn set_position(&self, pos: u64) {
        let mut st = self.state.lock().unwrap();
        st.pos = pos;
        self.update(&mut st);
    }
}
