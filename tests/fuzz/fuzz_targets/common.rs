// Shared by every fuzz target (included with `include!`): a per-process work folder laid out
// like the repository (studies/, sea-states/ with its data, a campaign with one run), so the
// seed files' relative paths resolve, and a helper that writes the fuzz input into it.
//
// The folder is on tmpfs (/dev/shm) when there is one and TMPDIR is not set: on ext4,
// rewriting a file in place flushes it to disk on close (auto_da_alloc), which made a target
// that writes its input (run_csv) wait for the disk on every execution (~300 exec/s).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

#[allow(dead_code)]
fn workdir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let shm = Path::new("/dev/shm");
        let base = if std::env::var_os("TMPDIR").is_none() && shm.is_dir() {
            shm.to_path_buf()
        } else {
            std::env::temp_dir()
        };
        let d = base.join(format!("wavepump-fuzz-{}", std::process::id()));
        let files: [(&str, &[u8]); 6] = [
            (
                "sea-states/lords-cove.toml",
                include_bytes!("../../../sea-states/lords-cove.toml"),
            ),
            (
                "sea-states/ndbc-jan-2018.toml",
                include_bytes!("../../../sea-states/ndbc-jan-2018.toml"),
            ),
            (
                "sea-states/data/mhkit_ndbc_swden_2018-01.txt",
                include_bytes!("../../../sea-states/data/mhkit_ndbc_swden_2018-01.txt"),
            ),
            (
                "studies/rao.csv",
                include_bytes!("../corpus/rao/seed-float.csv"),
            ),
            ("campaign/runs/r.csv", include_bytes!("../fixtures/run.csv")),
            (
                "campaign/campaign.toml",
                include_bytes!("../corpus/campaign/seed-virtual-nrc-one-run.toml"),
            ),
        ];
        for (rel, bytes) in files {
            let p = d.join(rel);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, bytes).unwrap();
        }
        d
    })
}

/// Writes `data` as `rel` in the work folder and returns its path.
#[allow(dead_code)]
fn put(rel: &str, data: &[u8]) -> PathBuf {
    let p = workdir().join(rel);
    std::fs::write(&p, data).unwrap();
    p
}
