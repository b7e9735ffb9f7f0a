//! `neumann render SCENE --frames A..B -o out/frame_%04d.exr`: a scene's `animation` rendered
//! frame by frame, resumable.
//!
//! Every output name is checked before any frame is rendered: a frame whose EXR is already
//! complete ([`super::frames::existing`]) is skipped (and its missing preview written from the
//! EXR), anything else under a frame's name is an error. Each frame is written preview first and
//! EXR last, each atomically, so a sequence stopped at any moment leaves only complete frames
//! under final names and the same command resumes it.

use super::frames::{Existing, Expected, FramePattern, FrameRange};
use crate::progress_bar::{Sequence, hms};
use crate::{Failure, RenderJob};
use neumann::film::Image;
use neumann::render::{Animation, RenderSettings};
use std::path::PathBuf;
use std::time::Instant;

struct Frame {
    number: u32,
    exr: PathBuf,
    preview: Option<PathBuf>,
    settings: RenderSettings,
}

pub fn run(
    job: &RenderJob,
    anim: Animation,
    range: FrameRange,
    exr: &FramePattern,
    preview: Option<&FramePattern>,
) -> Result<(), Failure> {
    range
        .check_within(anim.frames, "--frames")
        .map_err(Failure::user)?;
    if range.len() > 1 {
        for (flag, p) in [("-o", Some(exr)), ("--preview", preview)] {
            if p.is_some_and(|p| !p.has_number()) {
                return Err(Failure::user(format!(
                    "{flag}: `{}` has no frame number (%d, %04d, ...) for the {} frames {}..{}",
                    p.unwrap().path(0).display(),
                    range.len(),
                    range.start,
                    range.end
                )));
            }
        }
    }
    let quiet = job.args.quiet;
    let say = |msg: String| {
        if !quiet {
            eprintln!("{msg}");
        }
    };

    // Every frame's outputs, checked before anything is rendered or written.
    let cam = &job.scene.camera;
    let channels = job.channel_names();
    let (mut todo, mut done) = (Vec::new(), Vec::new());
    for number in range.frames() {
        let settings = RenderSettings {
            frame: number,
            ..job.settings.clone()
        };
        let f = Frame {
            number,
            exr: exr.path(number),
            preview: preview.map(|p| p.path(number)),
            settings,
        };
        job.check_outputs(&f.exr, f.preview.as_deref())?;
        let expected = Expected {
            frame: number,
            width: cam.width as usize,
            height: cam.height as usize,
            frame_seed: f.settings.sample_seed(),
            channels: &channels,
        };
        match (job.frame_existing(&f.exr, &expected, &f.settings)).map_err(Failure::user)? {
            Existing::Absent => todo.push(f),
            Existing::Complete => done.push(f),
        }
    }

    for f in &done {
        say(format!(
            "neumann: frame {}: {} is complete, skipped",
            f.number,
            f.exr.display()
        ));
        // A rerun may ask for previews an earlier run did not write (or one was deleted):
        // they are made from the EXR, tone-mapped as the render would have.
        if let Some(p) = f.preview.as_ref().filter(|p| !p.exists()) {
            match job.piece {
                // A piece's preview is its window's, developed from its film state.
                Some(_) => neumann::film::Film::read_state(&f.exr)
                    .and_then(|(film, _)| film.write_png(p, job.args.exposure)),
                None => Image::read_exr(&f.exr).and_then(|img| img.write_png(p, job.args.exposure)),
            }
            .map_err(Failure::user)?;
            say(format!(
                "neumann: frame {}: wrote its missing preview {}",
                f.number,
                p.display()
            ));
        }
    }
    if todo.is_empty() {
        say(format!(
            "neumann: frames {}..{}: all {} complete, nothing to render",
            range.start,
            range.end,
            range.len()
        ));
        return Ok(());
    }

    let start = Instant::now();
    let bar = Sequence::new(todo.len() as u32, quiet);
    for (i, f) in todo.iter().enumerate() {
        let i = i as u32;
        bar.begin(i, f.number);
        let out = job.render(&f.settings, &bar);
        if out.interrupted {
            // A partial frame under its final name would pass for a complete one on resume.
            return Err(Failure {
                msg: format!(
                    "interrupted during frame {}: frames written so far are complete; the same \
                     command resumes the sequence",
                    f.number
                ),
                code: 130,
            });
        }
        job.write(&out, &f.settings, &f.exr, f.preview.as_deref())?;
        bar.end(i);
        let s = &out.stats;
        bar.line(&format!(
            "neumann: {}: {} spp in {:.2} s, {:.2} M paths/s -> {}; {}",
            bar.label(i, f.number),
            out.spp,
            out.seconds,
            s.paths as f64 / out.seconds / 1e6,
            f.exr.display(),
            bar.summary()
        ));
        crate::warn_nonfinite(&out, &format!("frame {}: ", f.number));
        if job.args.stats {
            eprintln!(
                "neumann: stats: frame {}: paths {} rays {} shadow rays {}",
                f.number, s.paths, s.rays, s.shadow_rays
            );
        }
    }
    bar.finish();
    say(format!(
        "neumann: frames {}..{}: {} rendered, {} skipped, in {}",
        range.start,
        range.end,
        todo.len(),
        done.len(),
        hms(start.elapsed())
    ));
    Ok(())
}
