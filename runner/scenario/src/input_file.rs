//! Reading the user's input files with a size cap: a scenario, parameter or CSV file named
//! `/dev/zero` (or a huge one by mistake) is refused after its first bytes past the cap rather
//! than read until memory runs out. The caps are listed in scenarios/README.md ("Limits").

use std::io::Read;
use std::path::Path;

/// The largest scenario file, bytes (16 MiB: 100 000 waypoints take about 6 MB).
pub const MAX_SCENARIO_BYTES: u64 = 16 << 20;
/// The largest `model.params_file`, bytes (1 MiB; the full parameter set is about 2 kB).
pub const MAX_PARAMS_BYTES: u64 = 1 << 20;
/// The largest `reference.csv` file, bytes (64 MiB: about a million rows); also a baseline's
/// reference trace.
pub const MAX_CSV_BYTES: u64 = 64 << 20;
/// The largest `--baseline` file, bytes (1 GiB, as a shard's summary.json: the metrics of every
/// run of a batch).
pub const MAX_BASELINE_BYTES: u64 = 1 << 30;
/// The largest `--paper-claims` file, bytes (16 MiB; the shipped one is about 5 kB).
pub const MAX_CLAIMS_BYTES: u64 = 16 << 20;

/// Reads the UTF-8 text of `path`, or fails when it has more than `limit` bytes; `what` names
/// the kind of file in that error ("a scenario file").
/// A regular file larger than the limit is refused from its size, before any byte is read.
pub fn read_text(path: &Path, limit: u64, what: &str) -> std::io::Result<String> {
    String::from_utf8(read_bytes(path, limit, what)?).map_err(|_| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "stream did not contain valid UTF-8",
        )
    })
}

/// The bytes of `path`, refused as [`read_text`] refuses a file over `limit`.
pub fn read_bytes(path: &Path, limit: u64, what: &str) -> std::io::Result<Vec<u8>> {
    let too_large = || {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "the file is larger than {} MiB, the most {what} may be (scenarios/README.md, \"Limits\"); give a smaller file",
                limit >> 20
            ),
        )
    };
    let file = std::fs::File::open(path)?;
    if file.metadata()?.len() > limit {
        return Err(too_large());
    }
    let mut bytes = Vec::new();
    file.take(limit + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(too_large());
    }
    Ok(bytes)
}

/// `help` for a file that does not exist (a command can create it), nothing for one that cannot
/// be read otherwise (too large, no permission: the error says what to do).
pub fn help_if_missing(error: &std::io::Error, help: &'static str) -> &'static str {
    if error.kind() == std::io::ErrorKind::NotFound {
        help
    } else {
        ""
    }
}
