//! `place-cloud synth`: generates the labelled benchmark (SPEC 5).

use super::args::RawSynth;
use super::progress::Bar;
use super::Usage;
use place_cloud::synth::benchmark::{self as synth, SynthSettings};
use std::process::ExitCode;

fn parse_resolution(s: &str) -> anyhow::Result<[u32; 2]> {
    let (lo, hi) = SynthSettings::RESOLUTION_RANGE.into_inner();
    let bad = || {
        Usage(format!(
            "--resolution {s}: expected WxH, e.g. 320x240 ({lo}-{hi} each)"
        ))
    };
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    Ok([w, h])
}

/// Validates the flags and writes the benchmark.
pub fn run(args: &RawSynth) -> anyhow::Result<ExitCode> {
    let mut settings = SynthSettings {
        seed: args.seed,
        rooms: args.rooms,
        frames: args.frames,
        pictures: !args.no_pictures,
        ..SynthSettings::default()
    };
    settings.scan.resolution = parse_resolution(&args.resolution)?;
    settings.validate().map_err(super::flag_error)?;
    synth::check_output_dir(&args.out).map_err(|e| Usage(e.to_string()))?;

    let bar = Bar::new(
        args.rooms as u64,
        "{bar:30} {pos}/{len} rooms {msg} [{elapsed}]",
        "",
    );
    let start = std::time::Instant::now();
    let reports = synth::write_benchmark(&args.out, &settings, &synth::rulebook_labeller, &bar);
    bar.finish();
    let reports = reports?;
    for r in &reports {
        let t = &r.timings;
        println!(
            "{:16} {:7} points {:3} surfaces {:3} objects {} labellers  (scan {:.1} s, perception {:.1} s, labels {:.1} s; layout {})",
            r.entry.name,
            r.entry.points,
            r.surfaces,
            r.entry.objects,
            r.entry.labellers,
            t.scan / 1e3,
            t.perception / 1e3,
            t.labels / 1e3,
            r.attempts
        );
    }
    println!(
        "{} rooms in {} ({:.1} s)",
        reports.len(),
        args.out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}
