//! Runs the ray benchmark of [`glint::bench`] on one dump and prints its JSON lines, as
//! `glint bench-rays --packets` does: `cargo run --release --example bench_rays -- DUMP [THREADS]
//! [REPS]` (threads 0 or absent: one per core; reps default 3): every set single rays, then
//! packets of eight.

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let number = |i: usize, default: usize| -> Result<usize, String> {
        args.get(i).map_or(Ok(default), |s| s.parse().map_err(|_| format!("not a count: {s}")))
    };
    let (Some(dir), Ok(threads), Ok(reps)) = (args.first(), number(1, 0), number(2, 3)) else {
        eprintln!("usage: bench_rays DUMP [THREADS] [REPS]");
        return ExitCode::from(2);
    };
    use glint::bench::Mode;
    match glint::bench::run_dump(dir.as_ref(), threads, reps, &[Mode::Single, Mode::Packet8]) {
        Ok(lines) => {
            for l in lines {
                println!("{l}");
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
