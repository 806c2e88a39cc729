//! Named points of the write phase where a test stops a run, in test builds only.
//!
//! The writers of [`super::output`] call [`hit`] at each point. In a build that is not a test
//! build of this crate, `hit` is an empty inline function: the release binary has no hook, no
//! environment variable and no timing change. The test build (`cargo test --lib`) lets a test
//! install a hook ([`set_hook`]); the write-phase kill tests run a study in a child process
//! whose hook SIGKILLs the process at one named point (`report::write_phase_kills`).

/// A point of the write phase.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Failpoint {
    /// A file has been committed (fsynced and renamed into place): every [`super::write_atomic`]
    /// and [`super::CsvFile::commit`], the output folder's manifest included.
    FileCommitted,
    /// The manifest is written; the staging folder is about to be swapped in.
    BeforeSwap,
    /// The new result is in place; the old one (now under the staging name) is not yet
    /// removed.
    AfterSwap,
    /// The commit is complete.
    Committed,
}

/// Calls the installed hook (test builds) with `point`.
#[cfg(test)]
pub(crate) fn hit(point: Failpoint) {
    if let Some(hook) = HOOK.get() {
        hook(point);
    }
}

/// Nothing: only a test build has failpoints.
#[cfg(not(test))]
#[inline(always)]
pub(crate) fn hit(_point: Failpoint) {}

#[cfg(test)]
type Hook = Box<dyn Fn(Failpoint) + Send + Sync>;

#[cfg(test)]
static HOOK: std::sync::OnceLock<Hook> = std::sync::OnceLock::new();

/// Installs the process's hook (once; a test's child process installs it at its start).
#[cfg(test)]
pub(crate) fn set_hook(hook: Hook) {
    assert!(HOOK.set(hook).is_ok(), "the failpoint hook is set once");
}
