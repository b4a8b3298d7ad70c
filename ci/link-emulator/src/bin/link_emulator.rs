//! `link-emulator`: two pseudo-terminals joined by an emulated UART line (see the crate docs);
//! runs until SIGTERM or SIGINT. Exit status 0 on a signal, 2 on bad arguments or no ptys.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;
use stewart_link_emulator::{Emulator, Framing, LineConfig};

const USAGE: &str = "\
usage: link-emulator --link-a PATH --link-b PATH [--baud N] [--framing 8N1] [--latency-us N]
                     [--tx-buffer BYTES]

Opens two pseudo-terminals, links them at PATH A and PATH B (symlinks, as socat's link=), and
relays bytes between them full duplex at the true byte rate of the line: one character per
(start + data + parity + stop bits) / baud seconds in each direction at once, each delivered
--latency-us after its last bit. A direction takes bytes from its pty only while its transmit
buffer (--tx-buffer characters) has room; a writer that outruns the line then blocks once the
kernel's pty buffer in front of it is full. Prints `ready` when both ends exist. Stop it with
SIGTERM or SIGINT.

  --baud N          line rate, bit/s (default 115200)
  --framing F       data bits 5-8, parity N/E/O, stop bits 1/2 (default 8N1: 10 bits a byte)
  --latency-us N    one-way delay after each character, µs (default 0)
  --tx-buffer N     transmit buffer per direction, characters (default 256)";

struct Options {
    links: [PathBuf; 2],
    config: LineConfig,
}

fn parse(args: &[String]) -> Result<Options, String> {
    let mut links = [None, None];
    let mut config = LineConfig {
        baud: 115_200,
        framing: Framing::EIGHT_N_ONE,
        latency: Duration::ZERO,
        tx_buffer: 256,
    };
    let mut args = args.iter();
    while let Some(flag) = args.next() {
        let mut value = || {
            args.next()
                .ok_or_else(|| format!("{flag} needs a value"))
                .cloned()
        };
        let number = |text: String| {
            text.parse::<u64>()
                .map_err(|_| format!("{flag} {text}: not a whole number"))
        };
        match flag.as_str() {
            "--link-a" => links[0] = Some(PathBuf::from(value()?)),
            "--link-b" => links[1] = Some(PathBuf::from(value()?)),
            "--baud" => {
                config.baud = match number(value()?)? {
                    n @ 1..=100_000_000 => n as u32,
                    n => return Err(format!("--baud {n}: use 1 to 100000000")),
                }
            }
            "--framing" => config.framing = value()?.parse()?,
            "--latency-us" => config.latency = Duration::from_micros(number(value()?)?),
            "--tx-buffer" => {
                config.tx_buffer = match number(value()?)? {
                    n @ 1..=1_048_576 => n as usize,
                    n => return Err(format!("--tx-buffer {n}: use 1 to 1048576 characters")),
                }
            }
            "-h" | "--help" => return Err(String::new()),
            other => return Err(format!("unknown argument `{other}`")),
        }
    }
    match links {
        [Some(a), Some(b)] => Ok(Options {
            links: [a, b],
            config,
        }),
        _ => Err("--link-a and --link-b are required".to_string()),
    }
}

/// Blocks SIGTERM and SIGINT in every thread (so the relay threads inherit the mask) and
/// returns the set to wait on.
fn block_stop_signals() -> libc::sigset_t {
    // SAFETY: a zeroed sigset_t is initialised by sigemptyset before use.
    unsafe {
        let mut set: libc::sigset_t = std::mem::zeroed();
        libc::sigemptyset(&mut set);
        libc::sigaddset(&mut set, libc::SIGTERM);
        libc::sigaddset(&mut set, libc::SIGINT);
        libc::pthread_sigmask(libc::SIG_BLOCK, &set, std::ptr::null_mut());
        set
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let options = match parse(&args) {
        Ok(options) => options,
        Err(message) => {
            if !message.is_empty() {
                eprintln!("link-emulator: {message}");
            }
            eprintln!("{USAGE}");
            return ExitCode::from(2);
        }
    };
    let signals = block_stop_signals();
    let emulator = match Emulator::start(options.config) {
        Ok(emulator) => emulator,
        Err(e) => {
            eprintln!("link-emulator: cannot open two pseudo-terminals: {e}");
            return ExitCode::from(2);
        }
    };
    for (link, target) in options
        .links
        .iter()
        .zip([emulator.path_a(), emulator.path_b()])
    {
        let _ = std::fs::remove_file(link);
        if let Err(e) = std::os::unix::fs::symlink(target, link) {
            eprintln!(
                "link-emulator: {}: cannot link to {}: {e}",
                link.display(),
                target.display()
            );
            return ExitCode::from(2);
        }
    }
    let config = options.config;
    println!(
        "link-emulator: {} <-> {} at {} baud {} ({:.1} bytes/s each way), latency {} µs, \
         transmit buffer {} characters\nready",
        options.links[0].display(),
        options.links[1].display(),
        config.baud,
        config.framing,
        config.byte_rate(),
        config.latency.as_micros(),
        config.tx_buffer
    );
    let mut signal = 0;
    // SAFETY: waits on the set blocked above.
    unsafe { libc::sigwait(&signals, &mut signal) };
    let [a_to_b, b_to_a] = emulator.relayed();
    let result = emulator.stop();
    for link in &options.links {
        let _ = std::fs::remove_file(link);
    }
    eprintln!("link-emulator: stopped; relayed {a_to_b} bytes A -> B, {b_to_a} bytes B -> A");
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("link-emulator: relay failed: {e}");
            ExitCode::FAILURE
        }
    }
}
