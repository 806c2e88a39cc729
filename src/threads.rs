//! The global rayon pool, built once, fallibly and with a cap, before any parallel work.
//!
//! The thread count is the one asked for (the global `--threads N` flag), else
//! `RAYON_NUM_THREADS`, else the available parallelism. `--threads` 0 or above [`max_threads`]
//! (4 x the available parallelism, at most [`MAX_THREADS`]) is refused naming the flag;
//! `RAYON_NUM_THREADS` above it is capped with a notice:
//! results are bit-identical for any thread count, so the cap never changes an answer, and
//! `RAYON_NUM_THREADS=100000` no longer starts thousands of threads. A pool that cannot be
//! built (threads cannot be spawned, say under a memory cap) is an error, not a panic.
//! `docs/limits.md`, "Threads".

use crate::error::{Error, Result};

/// Absolute cap on the threads of the pool.
pub const MAX_THREADS: usize = 1024;

/// The variable rayon reads.
const ENV: &str = "RAYON_NUM_THREADS";

/// What [`init_global_pool`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PoolSetup {
    /// Threads of the pool.
    pub threads: usize,
    /// Set when the request was capped: what was asked for and the cap.
    pub notice: Option<String>,
}

/// Threads the pool may have on this machine: 4 x the available parallelism, at most
/// [`MAX_THREADS`].
pub fn max_threads() -> usize {
    (4 * available()).min(MAX_THREADS)
}

fn available() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The thread count for a request (`requested`, else `env`'s `RAYON_NUM_THREADS`; 0 or
/// unset: the available parallelism), capped at `cap`, with the notice of a cap.
pub(crate) fn thread_count(
    requested: Option<usize>,
    env: &dyn Fn(&str) -> Option<String>,
    cap: usize,
) -> Result<PoolSetup> {
    let (asked, from) = match requested {
        Some(0) => {
            return Err(Error::value(
                "--threads",
                "0 threads: give at least 1 (or leave --threads out for the default)",
            ))
        }
        Some(n) if n > cap => {
            return Err(Error::value(
                "--threads",
                format!(
                    "{n} is above the cap of {cap} threads (4 x the {} available cores, at most {MAX_THREADS})",
                    available()
                ),
            ))
        }
        Some(n) => (n, "--threads"),
        None => match env(ENV) {
            Some(v) => {
                let n = v.trim().parse::<usize>().map_err(|e| {
                    Error::failed(format!("{ENV}=`{v}`"), "not a whole number of threads", e)
                })?;
                (n, ENV)
            }
            None => (0, ""),
        },
    };
    let n = if asked == 0 { available() } else { asked };
    if n > cap {
        return Ok(PoolSetup {
            threads: cap,
            notice: Some(format!(
                "{from} {n} is above the cap of {cap} threads (4 x the {} available cores, at most {MAX_THREADS}): using {cap}",
                available()
            )),
        });
    }
    Ok(PoolSetup {
        threads: n,
        notice: None,
    })
}

/// Build the global pool with `requested` threads (see the module documentation); call it
/// once, before any parallel work.
pub fn init_global_pool(requested: Option<usize>) -> Result<PoolSetup> {
    let setup = thread_count(requested, &|k| std::env::var(k).ok(), max_threads())?;
    rayon::ThreadPoolBuilder::new()
        .num_threads(setup.threads)
        .build_global()
        .map_err(|e| {
            Error::failed(
                "the thread pool",
                format!(
                    "cannot start {} threads (give fewer with --threads or {ENV})",
                    setup.threads
                ),
                e,
            )
        })?;
    Ok(setup)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requests_are_capped_and_bad_values_refused() {
        let env = |v: &'static str| move |k: &str| (k == ENV).then(|| v.to_string());
        let capped = thread_count(None, &env("100000"), 8).unwrap();
        assert_eq!(capped.threads, 8);
        assert!(capped.notice.unwrap().contains("RAYON_NUM_THREADS 100000"));
        assert_eq!(thread_count(None, &env("3"), 8).unwrap().threads, 3);
        assert_eq!(thread_count(Some(2), &env("7"), 8).unwrap().threads, 2);
        assert_eq!(thread_count(Some(8), &env("7"), 8).unwrap().threads, 8);
        for bad in [0, 9] {
            let e = thread_count(Some(bad), &env("7"), 8).unwrap_err();
            assert!(e.to_string().contains("--threads"), "{e}");
        }
        let e = thread_count(None, &env("many"), 8).unwrap_err();
        assert!(e.to_string().contains("RAYON_NUM_THREADS=`many`"), "{e}");
        let default = thread_count(None, &|_| None, MAX_THREADS).unwrap();
        assert_eq!(default.threads, available().min(MAX_THREADS));
    }
}
