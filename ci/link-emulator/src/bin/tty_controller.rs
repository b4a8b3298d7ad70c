//! `tty-controller --device PATH [--verbose]`: the Rust controller loop (stewart-runtime, as in
//! the firmwares) serving a tty; exits 0 when the far end hangs up, 1 on a tty error, 2 on bad
//! arguments.

use std::path::PathBuf;
use std::process::ExitCode;

const USAGE: &str = "usage: tty-controller --device PATH [--verbose]";

fn main() -> ExitCode {
    let mut device = None;
    let mut verbose = false;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--device" => device = args.next().map(PathBuf::from),
            "--verbose" => verbose = true,
            _ => {
                eprintln!("tty-controller: unknown argument `{arg}`\n{USAGE}");
                return ExitCode::from(2);
            }
        }
    }
    let Some(device) = device else {
        eprintln!("tty-controller: --device is required\n{USAGE}");
        return ExitCode::from(2);
    };
    match stewart_link_emulator::tty_controller::serve(&device, verbose) {
        Ok(()) => {
            if verbose {
                eprintln!("tty-controller: hangup, exiting");
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("tty-controller: {}: {e}", device.display());
            ExitCode::FAILURE
        }
    }
}
